# punctual::agent: the robot-side task state machine and the agent stream protocol.
# Pure: links the core only (nlohmann-json is a private, header-only detail of the stream
# parser). The simulated fleet uses this library as it is.
add_library(punctual_agent
  src/StreamProtocol.cpp
  src/TaskAcceptance.cpp
  src/TaskAgent.cpp
)
add_library(punctual::agent ALIAS punctual_agent)
target_include_directories(punctual_agent PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(punctual_agent PUBLIC cxx_std_17)
target_link_libraries(punctual_agent
  PUBLIC punctual::core
  PRIVATE nlohmann_json::nlohmann_json punctual::warnings
)

# punctual-agent: the stream protocol over stdin or a UNIX socket, out over DDS.
add_executable(punctual_agent_app
  main.cpp
  app/AgentRunner.cpp
)
target_link_libraries(punctual_agent_app PRIVATE punctual::agent punctual::dds CLI11::CLI11 punctual::warnings)
set_target_properties(punctual_agent_app PROPERTIES OUTPUT_NAME punctual-agent)
install(TARGETS punctual_agent_app RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
