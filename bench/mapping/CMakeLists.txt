# Background mapping benchmark: semexp's occupancy map with frontiers against stock OctoMap on
# the committed house sequence, in the same process (plain executable, prints ratios).
add_executable(bench_background_mapping bench_background_mapping.cpp)
target_compile_options(bench_background_mapping PRIVATE ${SEMEXP_WARNINGS})
target_link_libraries(bench_background_mapping PRIVATE semexp_pipeline semexp::octomap semexp::opencv
                                                       PkgConfig::ZSTD)
target_compile_definitions(bench_background_mapping PRIVATE SEMEXP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
