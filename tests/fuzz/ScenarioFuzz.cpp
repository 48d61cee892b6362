// Fuzz target: the scenario YAML (sim_fleet/scenarios/, sim_fleet/README.md). Any text is
// either a scenario or a ScenarioError naming the place and the field; anything else (an
// abort, another exception, a sanitizer report, a hang) is a bug.
#include <cstddef>
#include <cstdint>
#include <string>

#include <punctual/sim/Scenario.hpp>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const punctual::sim::Scenario sc = punctual::sim::parse_scenario(text, "fuzz.yaml");
    // What the simulation derives from a parsed scenario first.
    (void)sc.obstacle_signature();
    for (const auto& r : sc.tasks.routes) (void)sc.route_key(r.home, r.goal);
    (void)sc.time_of_day(0.0);
    (void)sc.activity_factor(sc.time_of_day(3600.0));
  } catch (const punctual::sim::ScenarioError&) {
  }
  return 0;
}
