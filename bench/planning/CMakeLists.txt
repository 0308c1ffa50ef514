# One planning iteration on a house-size analytic map (the tests' dense-grid PlanningMap).
add_executable(bench_planning bench_planning.cpp
                              ${PROJECT_SOURCE_DIR}/tests/pipeline/planning/analytic_map.cpp)
target_compile_options(bench_planning PRIVATE ${SEMEXP_WARNINGS})
target_link_libraries(bench_planning PRIVATE semexp_pipeline)
