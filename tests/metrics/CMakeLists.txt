# punctual::metrics: the Prometheus exposition (checked by promtool check metrics) and the
# HTTP endpoints. Test names start with "metrics.".
find_program(PUNCTUAL_PROMTOOL promtool)
add_executable(punctual_metrics_tests MetricsTest.cpp)
target_link_libraries(punctual_metrics_tests PRIVATE
  punctual::metrics punctual::engine GTest::gtest GTest::gtest_main punctual::warnings)
target_compile_definitions(punctual_metrics_tests PRIVATE
  PUNCTUAL_PROMTOOL="${PUNCTUAL_PROMTOOL}")
set_target_properties(punctual_metrics_tests PROPERTIES
  RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
gtest_discover_tests(punctual_metrics_tests TEST_PREFIX "metrics." DISCOVERY_TIMEOUT 60
  PROPERTIES LABELS unit)
