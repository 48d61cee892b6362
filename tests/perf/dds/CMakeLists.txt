# punctual-bench-dds: one-way latency of a bare Fast DDS ping vs our writer/reader classes.
add_executable(punctual_bench_dds DdsLatencyBench.cpp)
target_link_libraries(punctual_bench_dds PRIVATE punctual::dds punctual::warnings)
target_compile_definitions(punctual_bench_dds PRIVATE
  PUNCTUAL_QOS_FILE="${PROJECT_SOURCE_DIR}/deploy/qos/punctual_profiles.xml")
set_target_properties(punctual_bench_dds PROPERTIES OUTPUT_NAME punctual-bench-dds)
