#Background map tests : the fast map against a dense reference, an analytic room, the OctoMap
#oracle on the committed house sequence, frontiers against a brute - force recount, deltas.
semexp_test(NAME test_pipeline_background LIBS semexp_pipeline semexp::octomap semexp::opencv)
