punctual_add_test(punctual_tools_tests
  SOURCES ToolsTest.cpp
  LIBS punctual::tools
)
