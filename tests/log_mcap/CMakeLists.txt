# MCAP container tests: conformance corpus, round trips, damage, crash safety, interop with
# @mcap/core (node).
semexp_test(NAME test_log_mcap LIBS semexp_log nlohmann_json::nlohmann_json ZLIB::ZLIB)

# Interop with @mcap/core, a reader and writer nobody here wrote. tests/node/mcap/interop.js
# drives mcap_interop_tool; it fails with a clear message when node or the npm packages
# (scripts/test.sh runs `npm ci` in tests/node) are missing.
add_executable(mcap_interop_tool tools/mcap_interop_tool.cpp)
target_compile_options(mcap_interop_tool PRIVATE ${SEMEXP_WARNINGS})
target_link_libraries(mcap_interop_tool PRIVATE semexp_log nlohmann_json::nlohmann_json)
find_program(SEMEXP_NODE node)
foreach(direction node_reads_semexp semexp_reads_node)
  if(SEMEXP_NODE)
    add_test(NAME log_mcap_interop_${direction}
             COMMAND ${SEMEXP_NODE} ${PROJECT_SOURCE_DIR}/tests/node/mcap/interop.js ${direction}
                     $<TARGET_FILE:mcap_interop_tool> ${CMAKE_CURRENT_BINARY_DIR}/interop_${direction})
  else()
    add_test(NAME log_mcap_interop_${direction}
             COMMAND sh -c "echo 'node not found: install Node.js 20 and run npm ci in tests/node' >&2; exit 1")
  endif()
  set_tests_properties(log_mcap_interop_${direction} PROPERTIES
                       WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} TIMEOUT 120)
endforeach()
