# punctual-service tests: configuration (unit) and end to end with real DDS on loopback and
# a real PostgreSQL (integration; skipped without a server unless PUNCTUAL_REQUIRE_PG=1).
# Test names start with "app." so that `ctest -R app` selects them.
find_program(PUNCTUAL_APP_PROMTOOL promtool)
if(NOT PUNCTUAL_APP_PROMTOOL)
  set(PUNCTUAL_APP_PROMTOOL "")
endif()
function(punctual_app_add_test name prefix)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main punctual::warnings)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  target_compile_definitions(${name} PRIVATE
    PUNCTUAL_EXAMPLE_CONFIG="${PROJECT_SOURCE_DIR}/deploy/service.yaml"
    PUNCTUAL_QOS_FILE="${PROJECT_SOURCE_DIR}/deploy/qos/punctual_profiles.xml"
    PUNCTUAL_AGENT_EXAMPLE="${PROJECT_SOURCE_DIR}/robot_agent/examples/task.jsonl"
    PUNCTUAL_SERVICE_BIN="$<TARGET_FILE:punctual_service>"
    PUNCTUAL_AGENT_BIN="$<TARGET_FILE:punctual_agent_app>"
    PUNCTUAL_MONITOR_BIN="$<TARGET_FILE:punctual_monitor>"
    PUNCTUAL_MAKE_PKI="${PROJECT_SOURCE_DIR}/deploy/security/make-pki.sh"
    PUNCTUAL_FREE_PG_PORT="${PROJECT_SOURCE_DIR}/deploy/free-pg-port.sh"
    PUNCTUAL_PROMTOOL="${PUNCTUAL_APP_PROMTOOL}")
  gtest_discover_tests(${name} TEST_PREFIX "${prefix}" DISCOVERY_TIMEOUT 60
    PROPERTIES LABELS "${ARG_LABELS}" TIMEOUT 120)
endfunction()

punctual_app_add_test(punctual_app_unit_tests "app."
  SOURCES ConfigTest.cpp TakeoverTest.cpp
  LIBS punctual::service_app
  LABELS unit
)

punctual_app_add_test(punctual_app_integration_tests "app."
  SOURCES AppTest.cpp AgentAcceptanceTest.cpp AgentDeliveryTest.cpp CommandLineTest.cpp
    LossyNetworkTest.cpp HighAvailabilityTest.cpp
    SecureServiceTest.cpp AppTestSupport.cpp
  LIBS punctual::service_app punctual::agent punctual::dds PostgreSQL::PostgreSQL spdlog::spdlog
  LABELS integration
)
# The end-to-end tests start these as child processes.
add_dependencies(punctual_app_integration_tests punctual_service punctual_agent_app punctual_monitor)
