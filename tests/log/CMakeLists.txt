semexp_test(NAME test_log LIBS semexp_log nlohmann_json::nlohmann_json)
