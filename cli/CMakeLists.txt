# cli/: the semexp command, one file per verb; each verb registers itself (cli/verb.hpp).
file(GLOB cli_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(semexp ${cli_srcs})
set_target_properties(semexp PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
target_include_directories(semexp PRIVATE ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
target_compile_options(semexp PRIVATE ${SEMEXP_WARNINGS})
target_compile_definitions(semexp PRIVATE SEMEXP_VERSION="${PROJECT_VERSION}")
target_link_libraries(semexp PRIVATE semexp_log semexp_pipeline semexp_sim semexp_recorder
  semexp_replay semexp_metrics semexp_viewer_export CLI11::CLI11 nlohmann_json::nlohmann_json)
