# The user-facing verbs end to end (record, metrics, campaign, report), run as the built binary.
semexp_test(NAME test_cli LIBS nlohmann_json::nlohmann_json)
