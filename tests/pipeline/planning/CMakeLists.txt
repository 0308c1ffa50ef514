semexp_test(NAME test_pipeline_planning LIBS semexp_pipeline semexp::ompl)
