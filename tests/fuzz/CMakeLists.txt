# libFuzzer targets for the parsers of untrusted input (PUNCTUAL_FUZZ=ON, clang only; see
# tests/fuzz/README.md). Each target links only the libraries it exercises; none opens a
# database or a DDS participant. Seed corpora: corpus/<target>/ and the shipped examples
# (tests/fuzz/run.sh gathers them); the converters' seeds are written by
# punctual-fuzz-seeds.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)

# punctual_add_fuzzer(NAME SOURCES a.cpp ... LIBS ...)
function(punctual_add_fuzzer name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS;INCLUDES" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS})
  target_include_directories(${name} PRIVATE ${ARG_INCLUDES})
  target_compile_features(${name} PRIVATE cxx_std_17)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
endfunction()

punctual_add_fuzzer(fuzz_agent_stream
  SOURCES AgentStreamFuzz.cpp ${PROJECT_SOURCE_DIR}/robot_agent/app/AgentRunner.cpp
  INCLUDES ${PROJECT_SOURCE_DIR}/robot_agent
  LIBS punctual::agent)

# The scenario parser and its load-time checks (the planner grid finds walled-in stations),
# not the simulation around it (no Box2D world is built).
punctual_add_fuzzer(fuzz_scenario
  SOURCES ScenarioFuzz.cpp ${PROJECT_SOURCE_DIR}/sim_fleet/src/Scenario.cpp
    ${PROJECT_SOURCE_DIR}/sim_fleet/src/KnownMap.cpp ${PROJECT_SOURCE_DIR}/sim_fleet/src/Planner.cpp
    ${PROJECT_SOURCE_DIR}/service/app/src/YamlKeys.cpp
  INCLUDES ${PROJECT_SOURCE_DIR}/sim_fleet/include ${PROJECT_SOURCE_DIR}/service/app/include
  LIBS punctual::core yaml-cpp Eigen3::Eigen)

# The configuration parser and its validation, not the service around it.
punctual_add_fuzzer(fuzz_service_config
  SOURCES ServiceConfigFuzz.cpp ${PROJECT_SOURCE_DIR}/service/app/src/ServiceConfig.cpp
    ${PROJECT_SOURCE_DIR}/service/app/src/YamlKeys.cpp
  INCLUDES ${PROJECT_SOURCE_DIR}/service/app/include
  LIBS punctual::engine punctual::store punctual::dds punctual::metrics yaml-cpp CLI11::CLI11)

punctual_add_fuzzer(fuzz_converters
  SOURCES ConvertersFuzz.cpp
  INCLUDES ${PROJECT_SOURCE_DIR}/service/dds/src
  LIBS punctual::dds punctual::agent)

punctual_add_fuzzer(fuzz_engine
  SOURCES EngineFuzz.cpp
  LIBS punctual::engine punctual::store spdlog::spdlog)

# Writes the converters' seeds (one serialized sample of each wire type).
add_executable(punctual_fuzz_seeds ConvertersSeeds.cpp)
target_link_libraries(punctual_fuzz_seeds PRIVATE punctual::dds)
set_target_properties(punctual_fuzz_seeds PROPERTIES
  OUTPUT_NAME punctual-fuzz-seeds RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
