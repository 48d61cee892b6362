# punctual::engine: the service logic between agent events, the history store and the
# service outputs. No middleware here: the DDS adapters and the app wire it up.
add_library(punctual_engine
  src/EndedTasks.cpp
  src/EngineConfig.cpp
  src/EngineMetrics.cpp
  src/HeldEvents.cpp
  src/InputChecks.cpp
  src/PredictionEngine.cpp
  src/OutputThrottle.cpp
  src/RouteCache.cpp
  src/TasksInFlight.cpp
)
add_library(punctual::engine ALIAS punctual_engine)
target_include_directories(punctual_engine
  PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src
)
target_compile_features(punctual_engine PUBLIC cxx_std_17)
target_link_libraries(punctual_engine
  PUBLIC punctual::core punctual::store
  PRIVATE spdlog::spdlog punctual::warnings
)
set_target_properties(punctual_engine PROPERTIES POSITION_INDEPENDENT_CODE ON)
