semexp_test(NAME test_recorder LIBS semexp_recorder semexp::opencv)
