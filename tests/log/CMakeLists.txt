semexp_test(NAME test_log LIBS semexp_log nlohmann_json::nlohmann_json)

# Foxglove compatibility, checked with tools nobody here wrote: node reads the committed v1 log
# (which the LogFixtureV1 tests prove today's writer still produces) with @mcap/core and
# validates its Foxglove channels against @foxglove/schemas. The npm packages come from
# tests/node/package.json ("npm ci" in tests/node). Fails, saying why, without node.
find_program(SEMEXP_NODE node)
if(SEMEXP_NODE)
  add_test(NAME LogFoxgloveNode
    COMMAND ${SEMEXP_NODE} ${PROJECT_SOURCE_DIR}/tests/node/foxglove/validate_foxglove.mjs
      ${PROJECT_SOURCE_DIR}/tests/data/logs/semexp_v1.mcap
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
else()
  add_test(NAME LogFoxgloveNode
    COMMAND sh -c "echo 'FAIL: node is not installed; the Foxglove schema test needs node 20 and npm ci in tests/node'; exit 1")
endif()
