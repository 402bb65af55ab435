#include "config_input.hpp"

#include <fmt/format.h>

#include <cmath>
#include <exception>
#include <typeinfo>

#include "swell/engine/config.hpp"
#include "swell/engine/stability.hpp"

namespace swell::fuzz {

ConfigInput split_config_input(const std::uint8_t* data, std::size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  ConfigInput in;
  const auto nul = bytes.find('\0');
  in.toml = bytes.substr(0, nul);
  if (nul == std::string::npos) return in;
  std::size_t start = nul + 1;
  while (start <= bytes.size()) {
    auto end = bytes.find('\n', start);
    if (end == std::string::npos) end = bytes.size();
    if (end > start) in.overrides.push_back(bytes.substr(start, end - start));
    start = end + 1;
  }
  return in;
}

namespace {

bool positive_finite(double v) { return std::isfinite(v) && v > 0.0; }

// What an accepted config must satisfy beyond "no exception": the quantities the engine derives
// from it before the first step are usable numbers.
std::string accepted_config_problem(const Config& c) {
  try {
    validate(c);
  } catch (const ConfigError& e) {
    return fmt::format("parse_config accepted a config that validate() rejects: {}", e.what());
  }
  const double nu0 = c.initial_volume_fraction();
  if (!(std::isfinite(nu0) && nu0 > 0.0 && nu0 < 1.0))
    return fmt::format("accepted config has initial volume fraction {}", nu0);
  if (!(c.growth.target_volume_fraction > nu0)) return "accepted config does not grow";
  const double tc = contact_duration(c, c.system.radius);
  const double limit = stability_limit(c, c.system.radius);
  const double dt = c.time.dt > 0.0 ? c.time.dt : tc / c.time.steps_per_contact;
  if (!positive_finite(tc)) return fmt::format("accepted config has contact duration {}", tc);
  if (!positive_finite(limit)) return fmt::format("accepted config has stability limit {}", limit);
  if (!positive_finite(dt) || !(dt < limit))
    return fmt::format("accepted config has time step {} (stability limit {})", dt, limit);
  return "";
}

std::string round_trip_problem(const Config& c) {
  const std::string text = to_toml(c);
  Config back;
  try {
    back = parse_config(text, {}, "to_toml");
  } catch (const ConfigError& e) {
    return fmt::format("to_toml() of an accepted config does not parse back: {}\n{}", e.what(), text);
  }
  const auto a = config_values(c), b = config_values(back);
  for (std::size_t k = 0; k < a.size(); ++k)
    if (!(a[k].second == b[k].second))
      return fmt::format("to_toml() round trip changes {}.{}: {} -> {}", a[k].first.section, a[k].first.key,
                         format_value(a[k].second), format_value(b[k].second));
  return "";
}

}  // namespace

std::string config_input_problem(const std::uint8_t* data, std::size_t size) {
  const ConfigInput in = split_config_input(data, size);
  try {
    const Config c = parse_config(in.toml, in.overrides, "fuzz.toml");
    std::string problem = accepted_config_problem(c);
    if (problem.empty()) problem = round_trip_problem(c);
    return problem;
  } catch (const ConfigError&) {
    return "";  // the one allowed way to refuse an input
  } catch (const std::exception& e) {
    return fmt::format("parse_config threw {} (not ConfigError): {}", typeid(e).name(), e.what());
  } catch (...) {
    return "parse_config threw a non-standard exception";
  }
}

}  // namespace swell::fuzz
