# punctual::sim: the simulated warehouse (Box2D world, Pioneer-like robots, laser,
# perception, navigation, task runner) and the punctual-sim executable.
add_library(punctual_sim
  src/Random.cpp
  src/Scenario.cpp
  src/KnownMap.cpp
  src/Planner.cpp
  src/Laser.cpp
  src/Perception.cpp
  src/World.cpp
  src/Obstacles.cpp
  src/NoiseModel.cpp
  src/Robot.cpp
  src/Simulation.cpp
  src/Output.cpp
  src/MapExport.cpp
  src/FleetManager.cpp
  src/InProcessLink.cpp
  src/DdsLink.cpp
  src/Runner.cpp
)
add_library(punctual::sim ALIAS punctual_sim)
target_include_directories(punctual_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(punctual_sim PUBLIC cxx_std_17)
target_link_libraries(punctual_sim
  PUBLIC punctual::core punctual::agent punctual::engine punctual::dds box2d::box2d Eigen3::Eigen
  PRIVATE punctual::store punctual::service_app yaml-cpp nlohmann_json::nlohmann_json
          spdlog::spdlog Threads::Threads punctual::warnings
)

add_executable(punctual_sim_app main.cpp)
set_target_properties(punctual_sim_app PROPERTIES OUTPUT_NAME punctual-sim)
target_link_libraries(punctual_sim_app PRIVATE punctual::sim CLI11::CLI11 punctual::warnings)

# Scenario files are looked up here by name (e.g. "paper_c1") when not given as a path.
target_compile_definitions(punctual_sim PRIVATE
  PUNCTUAL_SIM_SCENARIO_DIR="${CMAKE_CURRENT_SOURCE_DIR}/scenarios")

# The paper's evaluation and the predictors beyond it (punctual-experiments).
add_subdirectory(experiments)
install(TARGETS punctual_sim_app RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY scenarios/ DESTINATION ${CMAKE_INSTALL_DATADIR}/punctual/scenarios FILES_MATCHING PATTERN "*.yaml")
