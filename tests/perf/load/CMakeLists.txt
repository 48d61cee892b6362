# punctual-bench-load: one punctual-service process holding a fleet at 10 Hz in steady state
# (or, with --instances K [--netns], K shards by environment, each on a network-namespace host)
# (goal -> prediction latency against a bare Fast DDS ping under the same load, service CPU
# and RSS, missing predictions, rows). Needs a PostgreSQL server through the PG* variables.
add_executable(punctual_bench_load FleetLoadBench.cpp)
target_link_libraries(punctual_bench_load PRIVATE
  punctual::dds PostgreSQL::PostgreSQL punctual::warnings)
target_include_directories(punctual_bench_load PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../dds
  ${PROJECT_SOURCE_DIR}/tests/metrics)  # BarePing.hpp, HttpGet.hpp (the metrics endpoint)
target_compile_definitions(punctual_bench_load PRIVATE
  PUNCTUAL_QOS_FILE="${PROJECT_SOURCE_DIR}/deploy/qos/punctual_profiles.xml"
  PUNCTUAL_MAKE_PKI="${PROJECT_SOURCE_DIR}/deploy/security/make-pki.sh"
  PUNCTUAL_SERVICE_BIN="$<TARGET_FILE:punctual_service>")
set_target_properties(punctual_bench_load PROPERTIES OUTPUT_NAME punctual-bench-load)
add_dependencies(punctual_bench_load punctual_service)

# A smoke run of a few seconds in tests/run.sh (ctest): 20 robots, tasks of 2-4 s, every goal
# predicted and every finished task in PostgreSQL. Domain PUNCTUAL_TEST_DOMAIN (the bare ping
# on the next one); skipped (77) without PostgreSQL unless PUNCTUAL_REQUIRE_PG=1.
add_test(NAME perf.load_smoke
  COMMAND sh -c "exec '$<TARGET_FILE:punctual_bench_load>' --robots 20 --warmup 2 --duration 3 --task-min 2 --task-max 4 --ping-hz 20 --check --domain \"\${PUNCTUAL_TEST_DOMAIN:-142}\"")
set_tests_properties(perf.load_smoke PROPERTIES LABELS integration TIMEOUT 90 SKIP_RETURN_CODE 77)

# The same with two instances (shards by environment), each with its share of the fleet on a
# network-namespace host of its own (--netns): every goal predicted, every finished task in
# PostgreSQL, no agent sample of one shard received by the other instance, each instance's
# predictions as many as its shard's goals, and each host's observer reaching both
# instances. Needs root and ip: skipped (77) without them unless PUNCTUAL_REQUIRE_NETNS=1
# (tests/run.sh sets it when run as root), and without PostgreSQL unless PUNCTUAL_REQUIRE_PG=1.
add_test(NAME perf.load_shards_netns_smoke
  COMMAND sh -c "exec '$<TARGET_FILE:punctual_bench_load>' --instances 2 --netns --robots 40 --warmup 2 --duration 3 --task-min 2 --task-max 4 --ping-hz 20 --check --domain \"\${PUNCTUAL_TEST_DOMAIN:-142}\"")
set_tests_properties(perf.load_shards_netns_smoke PROPERTIES LABELS integration TIMEOUT 120 SKIP_RETURN_CODE 77)
