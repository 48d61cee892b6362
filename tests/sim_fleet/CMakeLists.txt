# Tests of the simulated warehouse (punctual::sim).
punctual_add_test(punctual_sim_tests
  SOURCES
    RandomTest.cpp
    NoiseModelTest.cpp
    ScenarioTest.cpp
    KinematicsTest.cpp
    LaserTest.cpp
    PlannerTest.cpp
    PerceptionTest.cpp
    SimulationTest.cpp
    OutputTest.cpp
    SeamsTest.cpp
    FleetManagerTest.cpp
    ScenarioLimitsTest.cpp
    StuckRobotTest.cpp
    ObstaclesTest.cpp
    SimCommandLineTest.cpp
    MapExportTest.cpp
  LIBS punctual::sim punctual::engine punctual::store yaml-cpp
)
target_compile_definitions(punctual_sim_tests PRIVATE
  PUNCTUAL_SIM_TEST_SCENARIOS="${PROJECT_SOURCE_DIR}/sim_fleet/scenarios"
  PUNCTUAL_SIM_BIN="$<TARGET_FILE:punctual_sim_app>")
add_dependencies(punctual_sim_tests punctual_sim_app)

# The fleet over the full stack against punctual-service and PostgreSQL (skipped without a
# server unless PUNCTUAL_REQUIRE_PG=1). Reuses the service suite's child-process and
# fresh-database helpers.
punctual_add_test(punctual_sim_integration_tests
  SOURCES
    FullStackTest.cpp
    DdsLinkTest.cpp
    ${PROJECT_SOURCE_DIR}/tests/app/AppTestSupport.cpp
  LIBS punctual::sim punctual::service_app punctual::dds PostgreSQL::PostgreSQL
  LABELS integration
)
target_include_directories(punctual_sim_integration_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/app)
target_compile_definitions(punctual_sim_integration_tests PRIVATE
  PUNCTUAL_SIM_TEST_SCENARIOS="${PROJECT_SOURCE_DIR}/sim_fleet/scenarios"
  PUNCTUAL_EXAMPLE_CONFIG="${PROJECT_SOURCE_DIR}/deploy/service.yaml"
  PUNCTUAL_QOS_FILE="${PROJECT_SOURCE_DIR}/deploy/qos/punctual_profiles.xml"
  PUNCTUAL_SERVICE_BIN="$<TARGET_FILE:punctual_service>"
  PUNCTUAL_MAKE_PKI="${PROJECT_SOURCE_DIR}/deploy/security/make-pki.sh")
add_dependencies(punctual_sim_integration_tests punctual_service)

add_subdirectory(experiments)
