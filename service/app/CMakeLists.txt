# punctual_service_app: the service assembled from its parts (config, store, DDS, engine),
# as a library so that tests run it in-process; punctual-service: its thin main.
add_library(punctual_service_app
  src/ServiceApp.cpp
  src/ServiceConfig.cpp
  src/Takeover.cpp
  src/YamlKeys.cpp
)
add_library(punctual::service_app ALIAS punctual_service_app)
target_include_directories(punctual_service_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(punctual_service_app PUBLIC cxx_std_17)
target_link_libraries(punctual_service_app
  PUBLIC punctual::engine punctual::store punctual::dds punctual::metrics yaml-cpp
  PRIVATE CLI11::CLI11 spdlog::spdlog Threads::Threads punctual::warnings
)

add_executable(punctual_service main.cpp)
target_link_libraries(punctual_service PRIVATE punctual::service_app punctual::warnings)
set_target_properties(punctual_service PROPERTIES OUTPUT_NAME punctual-service)
install(TARGETS punctual_service RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
