# punctual::metrics: the service's Prometheus metrics (prometheus-cpp core, an
# implementation of the engine's EngineMetrics seam) and its HTTP endpoints /metrics,
# /livez and /readyz (civetweb, which prometheus-cpp's own exposer uses).
find_package(prometheus-cpp CONFIG REQUIRED)
find_package(civetweb CONFIG REQUIRED)

add_library(punctual_metrics
  src/ListenAddress.cpp
  src/MetricsServer.cpp
  src/PrometheusMetrics.cpp
)
add_library(punctual::metrics ALIAS punctual_metrics)
target_include_directories(punctual_metrics PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(punctual_metrics PUBLIC cxx_std_17)
target_link_libraries(punctual_metrics
  PUBLIC punctual::engine punctual::store
  PRIVATE prometheus-cpp::core civetweb::civetweb Threads::Threads punctual::warnings
)
