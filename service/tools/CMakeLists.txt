# punctual-history: inspect and seed the histories in PostgreSQL from the command line.
add_executable(punctual_history HistoryTool.cpp main.cpp)
set_target_properties(punctual_history PROPERTIES OUTPUT_NAME punctual-history)
target_link_libraries(punctual_history PRIVATE punctual::core punctual::store CLI11::CLI11 punctual::warnings)
