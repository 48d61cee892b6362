# Benchmarks: run by hand (or by deploy scripts), never as timed tests.
add_subdirectory(store)
add_subdirectory(engine)
add_subdirectory(dds)
add_subdirectory(sim_fleet)
add_subdirectory(load)
