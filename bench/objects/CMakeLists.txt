# Object mapping benchmark on the bundled AWS house sequence (not run in CI).
add_executable(bench_objects bench_objects.cpp)
target_compile_options(bench_objects PRIVATE ${SEMEXP_WARNINGS})
target_link_libraries(bench_objects PRIVATE semexp_pipeline semexp::opencv nlohmann_json::nlohmann_json)
target_compile_definitions(bench_objects PRIVATE SEMEXP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
