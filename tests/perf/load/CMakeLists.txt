# punctual-bench-load: one punctual-service process holding a fleet at 10 Hz in steady state
# (goal -> prediction latency against a bare Fast DDS ping under the same load, service CPU
# and RSS, missing predictions, rows). Needs a PostgreSQL server through the PG* variables.
add_executable(punctual_bench_load FleetLoadBench.cpp)
target_link_libraries(punctual_bench_load PRIVATE
  punctual::dds PostgreSQL::PostgreSQL punctual::warnings)
target_include_directories(punctual_bench_load PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../dds)
target_compile_definitions(punctual_bench_load PRIVATE
  PUNCTUAL_QOS_FILE="${PROJECT_SOURCE_DIR}/deploy/qos/punctual_profiles.xml"
  PUNCTUAL_MAKE_PKI="${PROJECT_SOURCE_DIR}/deploy/security/make-pki.sh"
  PUNCTUAL_SERVICE_BIN="$<TARGET_FILE:punctual_service>")
set_target_properties(punctual_bench_load PROPERTIES OUTPUT_NAME punctual-bench-load)
add_dependencies(punctual_bench_load punctual_service)
