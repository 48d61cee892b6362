# punctual-bench-store: fills a PostgreSQL database with N history and auxiliary rows and
# prints median latencies of the store's queries. Run by hand (see schema/README.md).
add_executable(punctual_bench_store StoreBench.cpp)
set_target_properties(punctual_bench_store PROPERTIES OUTPUT_NAME punctual-bench-store)
target_link_libraries(punctual_bench_store PRIVATE punctual::store PostgreSQL::PostgreSQL CLI11::CLI11 punctual::warnings)

# punctual-bench-writer: the write-behind writer's drain rate into PostgreSQL. Run by hand.
add_executable(punctual_bench_writer WriterBench.cpp)
set_target_properties(punctual_bench_writer PROPERTIES OUTPUT_NAME punctual-bench-writer)
target_link_libraries(punctual_bench_writer PRIVATE punctual::store punctual::core PostgreSQL::PostgreSQL
                      CLI11::CLI11 spdlog::spdlog punctual::warnings)
target_include_directories(punctual_bench_writer PRIVATE ${PROJECT_SOURCE_DIR}/tests/perf)  # BenchDatabase.hpp
