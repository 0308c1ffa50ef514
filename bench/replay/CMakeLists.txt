# Replay throughput of a recorded demo flight, as a multiple of its flight time (issue 6).
add_executable(bench_replay bench_replay.cpp)
target_compile_options(bench_replay PRIVATE ${SEMEXP_WARNINGS})
target_include_directories(bench_replay PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(bench_replay PRIVATE SEMEXP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(bench_replay PRIVATE semexp_recorder semexp_replay)
