# One planning iteration on the real map of a recorded flight through the bundled house, and
# on a house-size analytic map (the tests' dense-grid PlanningMap).
add_executable(bench_planning bench_planning.cpp
                              ${PROJECT_SOURCE_DIR}/tests/pipeline/planning/analytic_map.cpp)
target_compile_options(bench_planning PRIVATE ${SEMEXP_WARNINGS})
target_include_directories(bench_planning PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(bench_planning PRIVATE SEMEXP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(bench_planning PRIVATE semexp_pipeline semexp_recorder semexp_replay)
