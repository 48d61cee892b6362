# punctual::dds: DDS adapters around the plain messages of punctual::core (converters,
# participant, agent event / service output / command writers and readers).
# tinyxml2 comes with libfastrtps-dev (a dependency of it); used to read profile names.
find_package(tinyxml2 REQUIRED)

add_library(punctual_dds
  src/Converters.cpp
  src/DdsAgentEvents.cpp
  src/DdsCommands.cpp
  src/DdsDispatcher.cpp
  src/DdsParticipant.cpp
  src/DiscoveryServer.cpp
  src/DdsServiceOutput.cpp
)
add_library(punctual::dds ALIAS punctual_dds)
target_include_directories(punctual_dds
  PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src
)
target_compile_features(punctual_dds PUBLIC cxx_std_17)
target_link_libraries(punctual_dds
  PUBLIC punctual::core punctual::idl Threads::Threads
  PRIVATE punctual::warnings tinyxml2::tinyxml2
)
# Where default_profiles_file() looks when nothing else is given.
include(GNUInstallDirs)
target_compile_definitions(punctual_dds PRIVATE
  PUNCTUAL_QOS_SOURCE_FILE="${PROJECT_SOURCE_DIR}/deploy/qos/punctual_profiles.xml"
  PUNCTUAL_QOS_INSTALL_FILE="${CMAKE_INSTALL_FULL_DATADIR}/punctual/qos/punctual_profiles.xml"
)
set_target_properties(punctual_dds PROPERTIES POSITION_INDEPENDENT_CODE ON)
install(FILES ${PROJECT_SOURCE_DIR}/deploy/qos/punctual_profiles.xml
  DESTINATION ${CMAKE_INSTALL_DATADIR}/punctual/qos)
