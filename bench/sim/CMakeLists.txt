# bench_sim: camera frame time (packets vs one ray at a time) and BVH build time on the house.
add_executable(bench_sim camera_bench.cpp)
target_compile_options(bench_sim PRIVATE ${SEMEXP_WARNINGS})
target_link_libraries(bench_sim PRIVATE semexp_sim)
target_compile_definitions(bench_sim PRIVATE SEMEXP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
