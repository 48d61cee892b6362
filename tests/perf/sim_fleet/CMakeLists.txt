# punctual-bench-sim: real-time factor of the simulated warehouse (run by hand).
add_executable(punctual_bench_sim BenchSim.cpp)
set_target_properties(punctual_bench_sim PROPERTIES OUTPUT_NAME punctual-bench-sim)
target_link_libraries(punctual_bench_sim PRIVATE punctual::sim punctual::warnings)

# punctual-bench-fleet: real-time factor with the service in-process and over the full stack
# (run by hand; the full-stack rows need a running punctual-service).
add_executable(punctual_bench_fleet BenchFleet.cpp)
set_target_properties(punctual_bench_fleet PROPERTIES OUTPUT_NAME punctual-bench-fleet)
target_link_libraries(punctual_bench_fleet PRIVATE punctual::sim punctual::warnings)
