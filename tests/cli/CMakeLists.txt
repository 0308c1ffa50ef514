# The user-facing verbs end to end (record, metrics, campaign, report), run as the built binary.
semexp_test(NAME test_cli LIBS nlohmann_json::nlohmann_json)
target_include_directories(test_cli PRIVATE ${PROJECT_SOURCE_DIR})
