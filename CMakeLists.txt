cmake_minimum_required(VERSION 3.25)
project(punctual VERSION 0.1.0 LANGUAGES C CXX)

# Release unless the caller asks for something else.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(PUNCTUAL_WERROR "Treat compiler warnings as errors (CI turns this on)" OFF)
option(PUNCTUAL_BUILD_TESTS "Build the test suites" ON)
# Only the libFuzzer targets of tests/fuzz and what they link, instrumented with libFuzzer,
# AddressSanitizer and UndefinedBehaviorSanitizer; use a separate build tree (build-fuzz).
option(PUNCTUAL_FUZZ "Build only the fuzz targets (tests/fuzz); needs clang" OFF)
# Everything (tests included) with AddressSanitizer and UndefinedBehaviorSanitizer, any
# recoverable report fatal; use a separate build tree (build-asan).
option(PUNCTUAL_SANITIZE "Build with -fsanitize=address,undefined" OFF)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
include(GNUInstallDirs)

# Warning flags for our own targets only (never for generated code).
add_library(punctual_warnings INTERFACE)
target_compile_options(punctual_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)
if(PUNCTUAL_WERROR)
  target_compile_options(punctual_warnings INTERFACE -Werror)
endif()
add_library(punctual::warnings ALIAS punctual_warnings)

if(PUNCTUAL_FUZZ OR PUNCTUAL_SANITIZE)
  # Only our code is instrumented: the Debian libraries (Fast DDS, yaml-cpp, ...) are not.
  set(punctual_sanitizers address,undefined)
  if(PUNCTUAL_FUZZ)
    if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
      message(FATAL_ERROR "PUNCTUAL_FUZZ: libFuzzer needs clang (-DCMAKE_CXX_COMPILER=clang++ "
                          "-DCMAKE_C_COMPILER=clang), got ${CMAKE_CXX_COMPILER_ID}")
    endif()
    set(punctual_sanitizers fuzzer-no-link,${punctual_sanitizers})
  endif()
  add_compile_options(-fsanitize=${punctual_sanitizers} -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(PostgreSQL REQUIRED)
find_package(fastcdr REQUIRED)
find_package(fastrtps REQUIRED)
find_package(box2d REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(spdlog REQUIRED)
find_package(nlohmann_json REQUIRED)

if(PUNCTUAL_FUZZ)
  # The libraries are built only as far as the fuzz targets need them.
  add_subdirectory(idl)
  add_subdirectory(service EXCLUDE_FROM_ALL)
  add_subdirectory(robot_agent EXCLUDE_FROM_ALL)
  add_subdirectory(tests/fuzz)
  return()
endif()

add_subdirectory(idl)
add_subdirectory(service)
add_subdirectory(robot_agent)
add_subdirectory(sim_fleet)
add_subdirectory(deploy)

if(PUNCTUAL_BUILD_TESTS)
  find_package(GTest REQUIRED)
  find_package(benchmark REQUIRED)
  enable_testing()
  add_subdirectory(tests)
endif()
