semexp_test(NAME test_metrics LIBS semexp_metrics semexp::opencv nlohmann_json::nlohmann_json)
