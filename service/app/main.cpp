// punctual-service: configuration from YAML and flags, then the service until SIGINT or
// SIGTERM. Everything else lives in punctual_service_app (ServiceConfig, ServiceApp).
#include <cstdio>

#include <punctual/app/ServiceApp.hpp>
#include <punctual/app/ServiceConfig.hpp>

int main(int argc, char** argv) {
  const punctual::CommandLine command_line = punctual::parse_command_line(argc, argv);
  if (!command_line.config) return command_line.exit_code;
  if (command_line.check_only) {
    std::printf("configuration ok\n");
    return 0;
  }
  return punctual::run_service(*command_line.config);
}
