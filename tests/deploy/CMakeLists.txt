# deploy/: `cmake --install` into a temporary prefix and run what it installed.
add_test(NAME deploy.install COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${CMAKE_BINARY_DIR})
set_tests_properties(deploy.install PROPERTIES LABELS unit TIMEOUT 300)

# deploy/prometheus/: the scrape configuration and alert rules are valid (promtool check), and
# each alert fires, and stays silent, where its unit tests say (promtool test rules).
find_program(PUNCTUAL_PROMTOOL promtool)
if(NOT PUNCTUAL_PROMTOOL)
  set(PUNCTUAL_PROMTOOL promtool-not-found-install-prometheus)
endif()
set(punctual_prometheus_dir ${PROJECT_SOURCE_DIR}/deploy/prometheus)
add_test(NAME deploy.prometheus.check_rules
  COMMAND ${PUNCTUAL_PROMTOOL} check rules ${punctual_prometheus_dir}/punctual-alerts.yml)
add_test(NAME deploy.prometheus.check_config
  COMMAND ${PUNCTUAL_PROMTOOL} check config ${punctual_prometheus_dir}/prometheus.yml)
add_test(NAME deploy.prometheus.test_rules
  COMMAND ${PUNCTUAL_PROMTOOL} test rules ${punctual_prometheus_dir}/punctual-alerts.test.yml
  WORKING_DIRECTORY ${punctual_prometheus_dir})
set_tests_properties(deploy.prometheus.check_rules deploy.prometheus.check_config
  deploy.prometheus.test_rules PROPERTIES LABELS unit TIMEOUT 60)
