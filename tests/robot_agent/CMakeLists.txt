# Robot agent tests: state machine, leg timing, obstacle accounting, the stream protocol.
# Test names start with "agent." so that `ctest -R agent` selects them.
add_executable(punctual_agent_tests
  LineSplitterTest.cpp
  StreamProtocolTest.cpp
  TaskAcceptanceTest.cpp
  TaskAgentTest.cpp
  ${PROJECT_SOURCE_DIR}/robot_agent/app/AgentRunner.cpp
)
target_include_directories(punctual_agent_tests PRIVATE ${PROJECT_SOURCE_DIR}/robot_agent)
target_link_libraries(punctual_agent_tests PRIVATE
  punctual::agent GTest::gtest GTest::gtest_main punctual::warnings)
target_compile_definitions(punctual_agent_tests PRIVATE
  PUNCTUAL_AGENT_EXAMPLE="${PROJECT_SOURCE_DIR}/robot_agent/examples/task.jsonl")
set_target_properties(punctual_agent_tests PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
gtest_discover_tests(punctual_agent_tests TEST_PREFIX "agent." DISCOVERY_TIMEOUT 60
  PROPERTIES LABELS unit)
