#pragma once
// Run configuration: every key of model.md section 6 plus the options the model names. The TOML
// file maps onto these structs one to one; defaults are the paper's table. A single table of
// field descriptors (config_fields()) drives parsing, validation, --set overrides, the HDF5
// parameter attributes and `swell info`, so the four can never disagree.
#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>

#include "swell/kernels/params.hpp"

namespace swell {

// Bad input: the message names the key, the value and what is allowed. The CLI exits with 2.
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct SystemConfig {
  std::int64_t n_per_side = 12;  // N = n^3 (G1)
  double box_length = 0.025;     // L
  double radius = 5e-4;          // a0
  double density = 2000.0;       // rho
};

struct GrowthConfig {
  double rate = 0.02;                    // g_r
  double target_volume_fraction = 0.75;  // nu_max
};

struct RelaxationConfig {
  double duration = 0.0;  // t_relax (G4)
};

struct TimeConfig {
  double steps_per_contact = 50.0;  // n_c of D3
  double dt = 0.0;                  // fixed time step; 0 means D3
};

struct DisorderConfig {
  double speed = 0.1;         // u_mix, RMS speed
  double duration = 0.0;      // t_mix, mixing at a0 before growth
  bool damping = false;       // background damping during the mixing phase
  std::uint64_t seed = 1;
};

struct DampingConfig {
  double background = 2e-5;             // gamma_b = 0.1 gamma_n
  double background_rotational = 1e-5;  // gamma_br = 0.05 gamma_n
};

struct OutputConfig {
  double interval = 0.01;  // dt_out
};

struct NeighborConfig {
  double skin = 0.1;  // pair-list skin, in units of the current largest radius
};

struct SafetyConfig {
  // Stop when an overlap exceeds this fraction of the smaller radius. At 1 the centre of the
  // smaller sphere reaches the surface of the other: a blow-up, not a dense packing. (The study's
  // high-friction runs reach overlaps of 0.5-0.6 radii at nu = 0.73-0.75 legitimately.)
  double max_overlap = 1.0;
};

struct Config {
  SystemConfig system;
  GrowthConfig growth;
  RelaxationConfig relaxation;
  TimeConfig time;
  DisorderConfig disorder;
  DampingConfig damping;
  OutputConfig output;
  NeighborConfig neighbor;
  SafetyConfig safety;
  kernels::ContactParams contact;  // [normal], [sliding], [rolling], [torsion], [contact]

  std::int64_t particle_count() const { return system.n_per_side * system.n_per_side * system.n_per_side; }
  double initial_volume_fraction() const;
};

using FieldValue = std::variant<double, std::int64_t, bool, std::string>;

struct FieldInfo {
  std::string section;
  std::string key;
  std::string unit;  // "1" for dimensionless, "" for text and switches
  std::string description;
};

// Every config key, in file order, with its value in `config`.
std::vector<std::pair<FieldInfo, FieldValue>> config_values(const Config& config);
std::string format_value(const FieldValue& value);

// Parses TOML text, applies --set overrides ("section.key=value"), fills defaults (some are
// relative, e.g. normal.k1 = 0.2 normal.k), validates every field and every relation.
// Throws ConfigError. `source` names the text in messages (a file name).
Config parse_config(const std::string& toml_text, const std::vector<std::string>& overrides,
                    const std::string& source = "config");
Config load_config(const std::string& path, const std::vector<std::string>& overrides);
std::string read_text_file(const std::string& path);  // throws ConfigError when unreadable

// The effective configuration as TOML, with units as comments.
std::string to_toml(const Config& config);

// Checks relations between fields and derived limits (time step, lattice, box). Throws ConfigError.
void validate(const Config& config);

}  // namespace swell
