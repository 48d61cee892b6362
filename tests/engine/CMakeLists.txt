# Engine tests against MemoryHistoryStore and a recording output. Test names start with
# "engine." so that `ctest -R engine` selects them.
add_executable(punctual_engine_tests EngineTest.cpp PredictorsEngineTest.cpp)
target_link_libraries(punctual_engine_tests PRIVATE
  punctual::engine punctual::store spdlog::spdlog GTest::gtest GTest::gtest_main punctual::warnings)
set_target_properties(punctual_engine_tests PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
gtest_discover_tests(punctual_engine_tests TEST_PREFIX "engine." DISCOVERY_TIMEOUT 60
  PROPERTIES LABELS unit)
