# punctual-experiments: a --quick run into a temporary folder; the report's structure and
# every rate in it against the rate recomputed from the task rows of its CSV.
punctual_add_test(punctual_experiments_tests
  SOURCES
    ReportCheck.cpp
    ExperimentsTest.cpp
    ExperimentsCommandLineTest.cpp
    CalibrationTest.cpp
    HarnessTest.cpp
  LIBS punctual::experiments
)
add_dependencies(punctual_experiments_tests punctual_experiments_app)
target_compile_definitions(punctual_experiments_tests PRIVATE
  PUNCTUAL_EXPERIMENTS_BIN="$<TARGET_FILE:punctual_experiments_app>")
target_compile_definitions(punctual_experiments_tests PRIVATE
  PUNCTUAL_EXPERIMENTS_REPORT_DIR="${PROJECT_SOURCE_DIR}/sim_fleet/experiments/report")

# --full-stack: the corridor over DDS to a punctual-service child and a real PostgreSQL
# (skipped without a server unless PUNCTUAL_REQUIRE_PG=1).
punctual_add_test(punctual_experiments_integration_tests
  SOURCES
    FullStackExperimentTest.cpp
    ReportCheck.cpp
    ${PROJECT_SOURCE_DIR}/tests/app/AppTestSupport.cpp
  LIBS punctual::experiments punctual::service_app punctual::dds PostgreSQL::PostgreSQL
  LABELS integration
)
target_include_directories(punctual_experiments_integration_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/app)
add_dependencies(punctual_experiments_integration_tests punctual_experiments_app punctual_service)
target_compile_definitions(punctual_experiments_integration_tests PRIVATE
  PUNCTUAL_EXPERIMENTS_BIN="$<TARGET_FILE:punctual_experiments_app>"
  PUNCTUAL_QOS_FILE="${PROJECT_SOURCE_DIR}/deploy/qos/punctual_profiles.xml"
  PUNCTUAL_SERVICE_BIN="$<TARGET_FILE:punctual_service>")
