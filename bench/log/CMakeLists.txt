# MCAP write/read throughput against @mcap/core (node) on the same payloads.
add_executable(bench_log_mcap mcap_bench.cpp)
target_compile_options(bench_log_mcap PRIVATE ${SEMEXP_WARNINGS})
target_link_libraries(bench_log_mcap PRIVATE semexp_log)
target_compile_definitions(bench_log_mcap PRIVATE SEMEXP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(bench_log_mcap PRIVATE nlohmann_json::nlohmann_json PkgConfig::ZSTD PkgConfig::LZ4)
