# punctual-bench-finish: store calls, PostgreSQL round trips and latency of a task's finish
# in the engine with the history full, refreshing changed routes against a full reload.
# Run by hand (see schema/README.md, "Route refresh after a finish").
add_executable(punctual_bench_finish FinishBench.cpp)
set_target_properties(punctual_bench_finish PROPERTIES OUTPUT_NAME punctual-bench-finish)
target_include_directories(punctual_bench_finish PRIVATE ${PROJECT_SOURCE_DIR}/tests/engine)
target_link_libraries(punctual_bench_finish PRIVATE punctual::engine punctual::store
                      PostgreSQL::PostgreSQL CLI11::CLI11 spdlog::spdlog punctual::warnings)
