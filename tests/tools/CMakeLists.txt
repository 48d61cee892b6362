punctual_add_test(punctual_tools_tests
  SOURCES HistoryInspectTest.cpp MonitorTableTest.cpp ToolsTest.cpp
  LIBS punctual::tools nlohmann_json::nlohmann_json
)
