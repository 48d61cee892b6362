# Tests of the simulated warehouse (punctual::sim).
punctual_add_test(punctual_sim_tests
  SOURCES
    RandomTest.cpp
    ScenarioTest.cpp
    KinematicsTest.cpp
    LaserTest.cpp
    PlannerTest.cpp
    PerceptionTest.cpp
    SimulationTest.cpp
  LIBS punctual::sim
)
target_compile_definitions(punctual_sim_tests PRIVATE
  PUNCTUAL_SIM_TEST_SCENARIOS="${PROJECT_SOURCE_DIR}/sim_fleet/scenarios")

add_subdirectory(experiments)
