add_executable(bench_metrics metrics_bench.cpp)
target_compile_options(bench_metrics PRIVATE ${SEMEXP_WARNINGS})
target_link_libraries(bench_metrics PRIVATE semexp_metrics)
