# punctual-bench-sim: real-time factor of the simulated warehouse (run by hand).
add_executable(punctual_bench_sim BenchSim.cpp)
set_target_properties(punctual_bench_sim PROPERTIES OUTPUT_NAME punctual-bench-sim)
target_link_libraries(punctual_bench_sim PRIVATE punctual::sim punctual::warnings)
