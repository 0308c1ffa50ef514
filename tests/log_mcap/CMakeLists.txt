# MCAP container tests: conformance corpus, round trips, damage, crash safety, interop with
# @mcap/core (node).
semexp_test(NAME test_log_mcap LIBS semexp_log nlohmann_json::nlohmann_json)
