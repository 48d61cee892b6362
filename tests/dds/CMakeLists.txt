# DDS tests: converter round trips (unit), loopback tests with real Fast DDS participants
# and the Cyclone DDS interop proof (integration). Every ctest name starts with "dds." so
# `ctest -R dds` selects them. Environment: PUNCTUAL_TEST_DOMAIN (default 142).
find_package(CycloneDDS REQUIRED)

# Like punctual_add_test, plus a "dds." prefix on each discovered test name. SERIAL: its
# tests run alone, with no other test beside them.
function(punctual_add_dds_test name)
  cmake_parse_arguments(ARG "SERIAL" "" "SOURCES;LIBS;LABELS;DEFINITIONS" ${ARGN})
  set(serial FALSE)
  if(ARG_SERIAL)
    set(serial TRUE)
  endif()
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main punctual::warnings)
  target_compile_definitions(${name} PRIVATE ${ARG_DEFINITIONS})
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  gtest_discover_tests(${name} TEST_PREFIX "dds." DISCOVERY_TIMEOUT 60
    PROPERTIES LABELS "${ARG_LABELS}" TIMEOUT 60 RUN_SERIAL ${serial})
endfunction()

# A robot agent in its own process, so that the tests can kill it (liveliness loss).
add_executable(punctual_dds_test_agent DdsTestAgent.cpp)
target_link_libraries(punctual_dds_test_agent PRIVATE punctual::dds punctual::warnings)
set_target_properties(punctual_dds_test_agent PROPERTIES
  OUTPUT_NAME punctual-dds-test-agent RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)

# Cyclone DDS reader of the prediction and task-accepted topics, in C, from the same IDL
# through idlc; configured with the shipped deploy/interop/cyclonedds.xml.
idlc_generate(TARGET punctual_cyclone_types FILES ${PUNCTUAL_IDL_FILE})
add_executable(punctual_dds_cyclone_reader CycloneReader.c)
target_link_libraries(punctual_dds_cyclone_reader PRIVATE punctual_cyclone_types CycloneDDS::ddsc)
set_target_properties(punctual_dds_cyclone_reader PROPERTIES
  OUTPUT_NAME punctual-dds-cyclone-reader RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
target_compile_options(punctual_dds_cyclone_reader PRIVATE -Wall -Wextra)

punctual_add_dds_test(punctual_dds_unit_tests
  SOURCES ConvertersTest.cpp DispatcherTest.cpp DiscoveryServerTest.cpp
  LIBS punctual::dds
  LABELS unit
)

punctual_add_dds_test(punctual_dds_wire_limits_tests
  SOURCES WireLimitsTest.cpp TestSupport.cpp
  LIBS punctual::dds punctual::engine punctual::store
  LABELS integration
  DEFINITIONS PUNCTUAL_QOS_FILE="${PROJECT_SOURCE_DIR}/deploy/qos/punctual_profiles.xml"
)

punctual_add_dds_test(punctual_dds_integration_tests
  SOURCES LoopbackTest.cpp LossyWireTest.cpp ProfilesTest.cpp InteropTest.cpp TestSupport.cpp
          MalformedSampleTest.cpp RobotPartitionTest.cpp ShardTest.cpp Ipv6DiscoveryTest.cpp
  LIBS punctual::dds
  LABELS integration
  DEFINITIONS
    PUNCTUAL_TEST_AGENT="$<TARGET_FILE:punctual_dds_test_agent>"
    PUNCTUAL_CYCLONE_READER="$<TARGET_FILE:punctual_dds_cyclone_reader>"
    PUNCTUAL_CYCLONE_CONFIG="${PROJECT_SOURCE_DIR}/deploy/interop/cyclonedds.xml"
    PUNCTUAL_QOS_FILE="${PROJECT_SOURCE_DIR}/deploy/qos/punctual_profiles.xml"
)
add_dependencies(punctual_dds_integration_tests punctual_dds_test_agent punctual_dds_cyclone_reader)
# MalformedSampleTest writes raw bytes through the participant's own publisher.
target_include_directories(punctual_dds_integration_tests PRIVATE ${PROJECT_SOURCE_DIR}/service/dds/src)

# DDS Security: a secure dashboard in its own process (exit checks), and the tests, which
# make a PKI with deploy/security/make-pki.sh in a temporary directory at test time.
add_executable(punctual_dds_secure_peer DdsSecurePeer.cpp)
target_link_libraries(punctual_dds_secure_peer PRIVATE punctual::dds punctual::warnings)
set_target_properties(punctual_dds_secure_peer PROPERTIES
  OUTPUT_NAME punctual-dds-secure-peer RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)

punctual_add_dds_test(punctual_dds_security_tests
  SOURCES SecurityTest.cpp TestSupport.cpp
  LIBS punctual::dds
  LABELS integration
  DEFINITIONS
    PUNCTUAL_SECURE_PEER="$<TARGET_FILE:punctual_dds_secure_peer>"
    PUNCTUAL_MAKE_PKI="${PROJECT_SOURCE_DIR}/deploy/security/make-pki.sh"
    PUNCTUAL_QOS_FILE="${PROJECT_SOURCE_DIR}/deploy/qos/punctual_profiles.xml"
)
add_dependencies(punctual_dds_security_tests punctual_dds_secure_peer)
# PartitionWriter.hpp writes through the participant's internals, as a hacked agent could.
target_include_directories(punctual_dds_security_tests PRIVATE ${PROJECT_SOURCE_DIR}/service/dds/src)

# Its own process: it loads a copy of the profiles with small instance limits.
# Alone: each test fills the service's instance limits.
punctual_add_dds_test(punctual_dds_flood_tests SERIAL
  SOURCES FloodTest.cpp TestSupport.cpp
  LIBS punctual::dds punctual::engine punctual::store spdlog::spdlog
  LABELS integration
  DEFINITIONS
    PUNCTUAL_QOS_FILE="${PROJECT_SOURCE_DIR}/deploy/qos/punctual_profiles.xml"
)
