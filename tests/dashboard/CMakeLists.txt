# Tests of punctual-dashboard: the pure core (state, coalescing queues, SSE framing, maps,
# configuration), the HTTP edge over real sockets (SSE resume with Last-Event-ID, a client that
# does not read), and a real browser (headless Chromium) on the page while a scripted fleet
# runs through punctual-service.
# Test names start with "dashboard." so that `ctest -R dashboard` selects them all.
add_executable(punctual_dashboard_tests
  ClientQueueTest.cpp
  DashboardTest.cpp
  SseTest.cpp
  MapFileTest.cpp
  ConfigTest.cpp
  HttpTest.cpp
)
target_link_libraries(punctual_dashboard_tests PRIVATE punctual::dashboard nlohmann_json::nlohmann_json
  GTest::gtest GTest::gtest_main punctual::warnings)
find_program(PUNCTUAL_PROMTOOL promtool)
target_compile_definitions(punctual_dashboard_tests PRIVATE PUNCTUAL_PROMTOOL="${PUNCTUAL_PROMTOOL}")
set_target_properties(punctual_dashboard_tests PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
gtest_discover_tests(punctual_dashboard_tests TEST_PREFIX "dashboard." DISCOVERY_TIMEOUT 60
  PROPERTIES LABELS unit TIMEOUT 60)

# The scripted fleet of the browser test.
add_executable(punctual_dashboard_fleet ScriptedFleet.cpp)
target_link_libraries(punctual_dashboard_fleet PRIVATE punctual::dds CLI11::CLI11 punctual::warnings)
set_target_properties(punctual_dashboard_fleet PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)

add_test(NAME dashboard.Browser.RobotsMoveAndAMissShowsWithinOneSecond
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/browser_test.py
    --dashboard $<TARGET_FILE:punctual_dashboard_app>
    --service $<TARGET_FILE:punctual_service>
    --fleet $<TARGET_FILE:punctual_dashboard_fleet>
    --config ${PROJECT_SOURCE_DIR}/deploy/demo-service.yaml
    --qos ${PROJECT_SOURCE_DIR}/deploy/qos/punctual_profiles.xml
    --artifacts ${CMAKE_BINARY_DIR}/tests/dashboard)
set_tests_properties(dashboard.Browser.RobotsMoveAndAMissShowsWithinOneSecond PROPERTIES
  LABELS integration TIMEOUT 180 RUN_SERIAL TRUE SKIP_RETURN_CODE 77)
add_dependencies(punctual_dashboard_fleet punctual_dashboard_app punctual_service)
