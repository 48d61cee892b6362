# punctual-bench-store: fills a PostgreSQL database with N history and auxiliary rows and
# prints median latencies of the store's queries. Run by hand (see schema/README.md).
add_executable(punctual_bench_store StoreBench.cpp)
set_target_properties(punctual_bench_store PROPERTIES OUTPUT_NAME punctual-bench-store)
target_link_libraries(punctual_bench_store PRIVATE punctual::store PostgreSQL::PostgreSQL CLI11::CLI11 punctual::warnings)
