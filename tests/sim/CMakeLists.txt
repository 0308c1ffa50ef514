semexp_test(NAME test_sim LIBS semexp_sim nlohmann_json::nlohmann_json)
# cli_test.cpp runs the semexp command's scene and sim verbs.
add_dependencies(test_sim semexp)
