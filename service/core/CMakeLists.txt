# punctual::core: the paper's formula, statistics, matching and the auxiliary rule.
# Pure: no DDS, no SQL, no clock.
add_library(punctual_core
  src/Auxiliary.cpp
  src/Evaluation.cpp
  src/Formula.cpp
  src/Matching.cpp
  src/Messages.cpp
  src/Outcome.cpp
  src/Plausibility.cpp
  src/Predictors.cpp
  src/Printable.cpp
  src/RateLimit.cpp
  src/Statistics.cpp
)
add_library(punctual::core ALIAS punctual_core)
target_include_directories(punctual_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(punctual_core PUBLIC cxx_std_17)
target_link_libraries(punctual_core PRIVATE punctual::warnings)
set_target_properties(punctual_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
