# punctual::dashboard: the live web dashboard. A pure core (the state of environments,
# robots and tasks, the JSON, the per-client coalescing queues, SSE framing, map files),
# the HTTP edge (cpp-httplib) and the DDS edge (punctual::dds); punctual-dashboard serves
# the page in web/ (plain HTML, CSS and JavaScript, no build step).
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
include(GNUInstallDirs)

add_library(punctual_dashboard STATIC
  src/ClientQueue.cpp
  src/Dashboard.cpp
  src/DashboardApp.cpp
  src/DashboardBridge.cpp
  src/DashboardConfig.cpp
  src/DashboardServer.cpp
  src/MapFile.cpp
  src/Sse.cpp
  src/SseSession.cpp
)
add_library(punctual::dashboard ALIAS punctual_dashboard)
target_include_directories(punctual_dashboard PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(punctual_dashboard PUBLIC cxx_std_17)
target_link_libraries(punctual_dashboard
  PUBLIC punctual::core punctual::dds Threads::Threads
  PRIVATE PkgConfig::HTTPLIB nlohmann_json::nlohmann_json yaml-cpp punctual::warnings
)
# Where default_web_root() looks when --web-root is not given.
target_compile_definitions(punctual_dashboard PRIVATE
  PUNCTUAL_DASHBOARD_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}/web"
  PUNCTUAL_DASHBOARD_INSTALL_DIR="${CMAKE_INSTALL_FULL_DATADIR}/punctual/dashboard"
)

add_executable(punctual_dashboard_app main.cpp)
set_target_properties(punctual_dashboard_app PROPERTIES OUTPUT_NAME punctual-dashboard)
target_link_libraries(punctual_dashboard_app PRIVATE punctual::dashboard CLI11::CLI11 punctual::warnings)

install(TARGETS punctual_dashboard_app RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES web/index.html web/dashboard.css web/dashboard.js
  DESTINATION ${CMAKE_INSTALL_DATADIR}/punctual/dashboard)
