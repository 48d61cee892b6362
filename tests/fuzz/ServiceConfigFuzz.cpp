// Fuzz target: the service configuration YAML (deploy/service.yaml) as punctual-service
// reads it at start: parse_service_config, then validate_config. Any text is either a
// configuration or a std::invalid_argument naming the field; anything else is a bug.
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

#include <punctual/app/ServiceConfig.hpp>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const punctual::ServiceConfig config = punctual::parse_service_config(text, "/nonexistent");
    punctual::validate_config(config);
  } catch (const std::invalid_argument&) {
  }
  return 0;
}
