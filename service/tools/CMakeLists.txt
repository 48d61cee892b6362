# Command-line tools around the service:
# - punctual-history: seed, inspect and export the histories in PostgreSQL;
# - punctual-monitor: a terminal dashboard over DDS: a table of the tasks in flight, or
#   (--log, or when stdout is not a terminal) a line per prediction, outcome and summary.
add_library(punctual_tools STATIC HistoryInspect.cpp HistoryTool.cpp Monitor.cpp MonitorTable.cpp)
add_library(punctual::tools ALIAS punctual_tools)
target_include_directories(punctual_tools PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(punctual_tools PUBLIC punctual::core punctual::store
                      PRIVATE nlohmann_json::nlohmann_json punctual::warnings)

add_executable(punctual_history main.cpp)
set_target_properties(punctual_history PROPERTIES OUTPUT_NAME punctual-history)
target_link_libraries(punctual_history PRIVATE punctual::tools CLI11::CLI11 punctual::warnings)

add_executable(punctual_monitor monitor_main.cpp)
set_target_properties(punctual_monitor PROPERTIES OUTPUT_NAME punctual-monitor)
target_link_libraries(punctual_monitor PRIVATE punctual::tools punctual::dds CLI11::CLI11 punctual::warnings)
install(TARGETS punctual_history punctual_monitor RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
