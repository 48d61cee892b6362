# Engine tests against MemoryHistoryStore and a recording output. Test names start with
# "engine." so that `ctest -R engine` selects them.
add_executable(punctual_engine_tests EngineTest.cpp EngineMetricsTest.cpp PredictorsEngineTest.cpp
  RouteRefreshTest.cpp TrustTest.cpp)
target_link_libraries(punctual_engine_tests PRIVATE
  punctual::engine punctual::store spdlog::spdlog GTest::gtest GTest::gtest_main punctual::warnings)
set_target_properties(punctual_engine_tests PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
gtest_discover_tests(punctual_engine_tests TEST_PREFIX "engine." DISCOVERY_TIMEOUT 60
  PROPERTIES LABELS unit)

# The engine against an oracle written from the paper, on random seeded streams with a
# restart, over both stores (the PostgreSQL runs skip without a server unless
# PUNCTUAL_REQUIRE_PG=1). `ctest -R Differential` selects them.
add_executable(punctual_engine_differential_tests
  DifferentialTest.cpp
  RouteRefreshTest.cpp
  ${PROJECT_SOURCE_DIR}/tests/store/PgTestSupport.cpp)
target_compile_definitions(punctual_engine_differential_tests PRIVATE PUNCTUAL_ROUTE_REFRESH_PG)
target_include_directories(punctual_engine_differential_tests PRIVATE
  ${PROJECT_SOURCE_DIR}/tests/store)
target_link_libraries(punctual_engine_differential_tests PRIVATE
  punctual::engine punctual::store spdlog::spdlog PostgreSQL::PostgreSQL Threads::Threads
  GTest::gtest GTest::gtest_main punctual::warnings)
set_target_properties(punctual_engine_differential_tests PROPERTIES
  RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
gtest_discover_tests(punctual_engine_differential_tests TEST_PREFIX "engine." DISCOVERY_TIMEOUT 60
  PROPERTIES LABELS integration TIMEOUT 120)
