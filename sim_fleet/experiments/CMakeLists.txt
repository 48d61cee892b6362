# punctual::experiments: the paper's evaluation (section V) on the simulator and the
# predictors beyond it, and the punctual-experiments executable that writes the report.
add_library(punctual_experiments
  src/ExperimentRow.cpp
  src/Plan.cpp
  src/Calibration.cpp
  src/Harness.cpp
  src/Report.cpp
  src/App.cpp
)
add_library(punctual::experiments ALIAS punctual_experiments)
target_include_directories(punctual_experiments PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(punctual_experiments PUBLIC cxx_std_17)
target_link_libraries(punctual_experiments
  PUBLIC punctual::sim punctual::engine punctual::store punctual::core
  PRIVATE punctual::dds PostgreSQL::PostgreSQL spdlog::spdlog punctual::warnings
)
# The experiments' own scenario files (e.g. corridor_return.yaml).
target_compile_definitions(punctual_experiments PRIVATE
  PUNCTUAL_EXPERIMENTS_SCENARIO_DIR="${CMAKE_CURRENT_SOURCE_DIR}/scenarios")

add_executable(punctual_experiments_app main.cpp)
set_target_properties(punctual_experiments_app PROPERTIES OUTPUT_NAME punctual-experiments)
target_link_libraries(punctual_experiments_app PRIVATE punctual::experiments CLI11::CLI11 punctual::warnings)
