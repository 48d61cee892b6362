# The central prediction service: a pure core, the PostgreSQL store, the DDS adapters,
# the engine that ties them together, the punctual-service executable, the tools and the
# web dashboard.
add_subdirectory(core)
add_subdirectory(store)
add_subdirectory(dds)
add_subdirectory(engine)
add_subdirectory(metrics)
add_subdirectory(app)
add_subdirectory(tools)
add_subdirectory(dashboard)
