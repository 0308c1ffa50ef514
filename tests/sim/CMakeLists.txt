semexp_test(NAME test_sim LIBS semexp_sim)
