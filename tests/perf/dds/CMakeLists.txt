# punctual-bench-dds: one-way latency of a bare Fast DDS ping vs our writer/reader classes,
# without and with DDS Security (a PKI made by deploy/security/make-pki.sh for the run).
add_executable(punctual_bench_dds DdsLatencyBench.cpp)
target_link_libraries(punctual_bench_dds PRIVATE punctual::dds punctual::warnings)
target_compile_definitions(punctual_bench_dds PRIVATE
  PUNCTUAL_QOS_FILE="${PROJECT_SOURCE_DIR}/deploy/qos/punctual_profiles.xml"
  PUNCTUAL_MAKE_PKI="${PROJECT_SOURCE_DIR}/deploy/security/make-pki.sh")
set_target_properties(punctual_bench_dds PROPERTIES OUTPUT_NAME punctual-bench-dds)

# punctual-bench-prediction: the service's prediction latency end to end (agent writer ->
# DdsAgentEventReader -> PredictionEngine over a MemoryHistoryStore -> DdsServiceOutputWriter
# -> reader), against a bare Fast DDS ping-pong of the same messages, without and with
# DDS Security.
add_executable(punctual_bench_prediction PredictionBench.cpp)
target_link_libraries(punctual_bench_prediction PRIVATE
  punctual::dds punctual::engine punctual::store spdlog::spdlog punctual::warnings)
target_compile_definitions(punctual_bench_prediction PRIVATE
  PUNCTUAL_QOS_FILE="${PROJECT_SOURCE_DIR}/deploy/qos/punctual_profiles.xml"
  PUNCTUAL_MAKE_PKI="${PROJECT_SOURCE_DIR}/deploy/security/make-pki.sh")
set_target_properties(punctual_bench_prediction PROPERTIES OUTPUT_NAME punctual-bench-prediction)

# punctual-bench-throughput: a whole fleet reporting at once (starts, predictions, finishes
# per second, prediction latency under the burst), the engine over PostgreSQL against in
# memory, in one run. Needs a PostgreSQL server through the PG* variables.
add_executable(punctual_bench_throughput ThroughputBench.cpp)
target_link_libraries(punctual_bench_throughput PRIVATE
  punctual::dds punctual::engine punctual::store PostgreSQL::PostgreSQL spdlog::spdlog punctual::warnings)
target_compile_definitions(punctual_bench_throughput PRIVATE
  PUNCTUAL_QOS_FILE="${PROJECT_SOURCE_DIR}/deploy/qos/punctual_profiles.xml"
  PUNCTUAL_MAKE_PKI="${PROJECT_SOURCE_DIR}/deploy/security/make-pki.sh")
set_target_properties(punctual_bench_throughput PROPERTIES OUTPUT_NAME punctual-bench-throughput)
target_include_directories(punctual_bench_throughput PRIVATE ${PROJECT_SOURCE_DIR}/tests/perf)  # BenchDatabase.hpp
