semexp_test(NAME test_replay LIBS semexp_recorder semexp_replay semexp_log)
