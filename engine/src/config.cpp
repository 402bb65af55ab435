#include "swell/engine/config.hpp"

#include <fmt/format.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <optional>
#include <set>
#include <sstream>
#include <toml++/toml.h>

#include "swell/engine/stability.hpp"

namespace swell {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kInf = std::numeric_limits<double>::infinity();

enum class Kind { Real, Integer, Boolean, Text };

struct Range {
  double lo = -kInf, hi = kInf;
  bool lo_open = false, hi_open = false;
};
Range positive() { return {0.0, kInf, true, false}; }
Range non_negative() { return {0.0, kInf, false, false}; }

struct Field {
  FieldInfo info;
  Kind kind;
  std::function<FieldValue(const Config&)> get;
  std::function<void(Config&, const FieldValue&)> set;
  std::function<FieldValue(const Config&)> fallback;  // default, may depend on earlier fields
  Range range;
  std::vector<std::string> choices;  // Text fields
  std::string name() const { return info.section + "." + info.key; }
};

Field real(std::string section, std::string key, std::string unit, std::string description,
           std::function<double&(Config&)> ref, std::function<double(const Config&)> fallback,
           Range range) {
  Field f;
  f.info = {std::move(section), std::move(key), std::move(unit), std::move(description)};
  f.kind = Kind::Real;
  f.get = [ref](const Config& c) { return FieldValue(ref(const_cast<Config&>(c))); };
  f.set = [ref](Config& c, const FieldValue& v) { ref(c) = std::get<double>(v); };
  f.fallback = [fallback](const Config& c) { return FieldValue(fallback(c)); };
  f.range = range;
  return f;
}
std::function<double(const Config&)> constant(double v) {
  return [v](const Config&) { return v; };
}

// The table. Order matters: relative defaults read fields set earlier.
const std::vector<Field>& fields() {
  static const std::vector<Field> table = [] {
    using kernels::TangentialParams;
    std::vector<Field> t;
    {
      Field f;
      f.info = {"system", "n_per_side", "1", "particles per side of the lattice, N = n^3 (G1)"};
      f.kind = Kind::Integer;
      f.get = [](const Config& c) { return FieldValue(c.system.n_per_side); };
      f.set = [](Config& c, const FieldValue& v) { c.system.n_per_side = std::get<std::int64_t>(v); };
      f.fallback = [](const Config&) { return FieldValue(std::int64_t{12}); };
      f.range = {3, 1000, false, false};
      t.push_back(f);
    }
    t.push_back(real("system", "box_length", "10 mm", "side L of the periodic cube",
                     [](Config& c) -> double& { return c.system.box_length; }, constant(0.025), positive()));
    t.push_back(real("system", "radius", "10 mm", "initial radius a0",
                     [](Config& c) -> double& { return c.system.radius; }, constant(5e-4), positive()));
    t.push_back(real("system", "density", "1 kg/m^3", "material density rho",
                     [](Config& c) -> double& { return c.system.density; }, constant(2000.0), positive()));
    t.push_back(real("growth", "rate", "1/us", "radius growth rate g_r, da/dt = g_r a (G3)",
                     [](Config& c) -> double& { return c.growth.rate; }, constant(0.02), positive()));
    t.push_back(real("growth", "target_volume_fraction", "1", "solid fraction nu_max where growth stops",
                     [](Config& c) -> double& { return c.growth.target_volume_fraction; }, constant(0.75),
                     Range{0.0, 1.0, true, true}));
    t.push_back(real("relaxation", "duration", "us", "relaxation at constant radius after growth (G4)",
                     [](Config& c) -> double& { return c.relaxation.duration; }, constant(0.0), non_negative()));
    t.push_back(real("time", "steps_per_contact", "1", "n_c: dt = t_c(k, current mass)/n_c (D3)",
                     [](Config& c) -> double& { return c.time.steps_per_contact; }, constant(50.0),
                     Range{2.0, 1e6, false, false}));
    t.push_back(real("time", "dt", "us", "fixed time step; 0 selects D3",
                     [](Config& c) -> double& { return c.time.dt; }, constant(0.0), non_negative()));
    t.push_back(real("disorder", "speed", "1e4 m/s", "RMS speed u_mix of the initial velocities (G2)",
                     [](Config& c) -> double& { return c.disorder.speed; }, constant(0.1), non_negative()));
    t.push_back(real("disorder", "duration", "us", "mixing phase t_mix at radius a0 before growth",
                     [](Config& c) -> double& { return c.disorder.duration; }, constant(0.0), non_negative()));
    {
      Field f;
      f.info = {"disorder", "damping", "", "background damping on during the mixing phase"};
      f.kind = Kind::Boolean;
      f.get = [](const Config& c) { return FieldValue(c.disorder.damping); };
      f.set = [](Config& c, const FieldValue& v) { c.disorder.damping = std::get<bool>(v); };
      f.fallback = [](const Config&) { return FieldValue(false); };
      t.push_back(f);
    }
    {
      Field f;
      f.info = {"disorder", "seed", "1", "seed of the counter-based random generator"};
      f.kind = Kind::Integer;
      f.get = [](const Config& c) { return FieldValue(static_cast<std::int64_t>(c.disorder.seed)); };
      f.set = [](Config& c, const FieldValue& v) {
        c.disorder.seed = static_cast<std::uint64_t>(std::get<std::int64_t>(v));
      };
      f.fallback = [](const Config&) { return FieldValue(std::int64_t{1}); };
      f.range = {0, 9.2e18, false, false};
      t.push_back(f);
    }
    t.push_back(real("normal", "k", "1e6 N/m", "maximal elastic stiffness k2_hat (N1)",
                     [](Config& c) -> double& { return c.contact.normal.k2_hat; }, constant(100.0), positive()));
    t.push_back(real("normal", "k1", "1e6 N/m", "plastic loading stiffness k1 (default 0.2 normal.k)",
                     [](Config& c) -> double& { return c.contact.normal.k1; },
                     [](const Config& c) { return 0.2 * c.contact.normal.k2_hat; }, positive()));
    t.push_back(real("normal", "kc", "1e6 N/m", "adhesion stiffness kc (default normal.k)",
                     [](Config& c) -> double& { return c.contact.normal.kc; },
                     [](const Config& c) { return c.contact.normal.k2_hat; }, non_negative()));
    t.push_back(real("normal", "phi_f", "1", "plasticity range phi_f (N1)",
                     [](Config& c) -> double& { return c.contact.normal.phi_f; }, constant(0.05), positive()));
    t.push_back(real("normal", "gamma", "1 kg/s", "normal viscosity gamma_n (N7)",
                     [](Config& c) -> double& { return c.contact.normal.gamma; }, constant(2e-4), non_negative()));

    auto mode = [&t](const std::string& section, TangentialParams kernels::ContactParams::*member,
                     std::function<double(const Config&)> mu_default_static,
                     std::function<double(const Config&)> mu_default_dynamic, const std::string& mu_note) {
      t.push_back(real(section, "k", "1e6 N/m", section + " stiffness (default 0.2 normal.k)",
                       [member](Config& c) -> double& { return (c.contact.*member).k; },
                       [](const Config& c) { return 0.2 * c.contact.normal.k2_hat; }, positive()));
      t.push_back(real(section, "gamma", "1 kg/s", section + " viscosity (default 0.25 normal.gamma)",
                       [member](Config& c) -> double& { return (c.contact.*member).gamma; },
                       [](const Config& c) { return 0.25 * c.contact.normal.gamma; }, non_negative()));
      t.push_back(real(section, "mu_static", "1", section + " static Coulomb coefficient" + mu_note,
                       [member](Config& c) -> double& { return (c.contact.*member).mu_static; },
                       std::move(mu_default_static), non_negative()));
      t.push_back(real(section, "mu_dynamic", "1", section + " dynamic Coulomb coefficient" + mu_note,
                       [member](Config& c) -> double& { return (c.contact.*member).mu_dynamic; },
                       std::move(mu_default_dynamic), non_negative()));
    };
    mode("sliding", &kernels::ContactParams::sliding, constant(1.0), constant(1.0), "");
    mode("rolling", &kernels::ContactParams::rolling, constant(0.1), constant(0.1), "");
    mode("torsion", &kernels::ContactParams::torsion,
         [](const Config& c) { return c.contact.rolling.mu_static; },
         [](const Config& c) { return c.contact.rolling.mu_dynamic; }, " (default: the rolling value)");

    t.push_back(real("damping", "background", "1 kg/s", "background damping gamma_b (B1, default 0.1 normal.gamma)",
                     [](Config& c) -> double& { return c.damping.background; },
                     [](const Config& c) { return 0.1 * c.contact.normal.gamma; }, non_negative()));
    t.push_back(real("damping", "background_rotational", "1 kg/s",
                     "background rotational damping gamma_br (B2, default 0.05 normal.gamma)",
                     [](Config& c) -> double& { return c.damping.background_rotational; },
                     [](const Config& c) { return 0.05 * c.contact.normal.gamma; }, non_negative()));
    t.push_back(real("output", "interval", "us", "time between samples of the series, dt_out (G5)",
                     [](Config& c) -> double& { return c.output.interval; }, constant(0.01), positive()));
    // 0.1: the whole default run took 230 s against 254 s at 0.25, run side by side (1267
    // pair-list builds against 509: a build costs 0.15-1 ms, the candidates apart cost every
    // step); 0.05 was no better (207 s against 209 s, side by side, a later build). The
    // trajectory does not depend on the skin, bit for bit (docs/benchmarks.md). Since the sixth
    // session the kernels run on a pair list filtered from this list with a thinner skin.
    t.push_back(real("neighbor", "skin", "largest radius",
                     "neighbour-list skin, in units of the current largest radius (widened while particles are fast, "
                     "so that a list lasts ~100 steps; at most 1); the pair list the kernels run on is filtered from it",
                     [](Config& c) -> double& { return c.neighbor.skin; }, constant(0.1),
                     Range{0.0, 4.0, true, false}));
    t.push_back(real("safety", "max_overlap", "smaller radius",
                     "stop the run when an overlap exceeds this fraction of the smaller radius",
                     [](Config& c) -> double& { return c.safety.max_overlap; }, constant(1.0),
                     Range{0.0, 2.0, true, false}));
    {
      Field f;
      f.info = {"contact", "lever", "", "lever L of rolling and torsion: effective_diameter (d_ij) or half_effective_diameter"};
      f.kind = Kind::Text;
      f.choices = {"effective_diameter", "half_effective_diameter"};
      f.get = [](const Config& c) {
        return FieldValue(std::string(c.contact.lever == kernels::Lever::EffectiveDiameter
                                          ? "effective_diameter" : "half_effective_diameter"));
      };
      f.set = [](Config& c, const FieldValue& v) {
        c.contact.lever = std::get<std::string>(v) == "effective_diameter"
                              ? kernels::Lever::EffectiveDiameter : kernels::Lever::HalfEffectiveDiameter;
      };
      f.fallback = [](const Config&) { return FieldValue(std::string("effective_diameter")); };
      t.push_back(f);
    }
    {
      Field f;
      f.info = {"contact", "coulomb_normal_force", "",
                "normal force of the Coulomb limits (S3): adhesion_corrected, max(0, f_n + kc delta), or absolute, abs(f_n)"};
      f.kind = Kind::Text;
      f.choices = {"adhesion_corrected", "absolute"};
      f.get = [](const Config& c) {
        return FieldValue(std::string(c.contact.coulomb == kernels::CoulombNormalForce::AdhesionCorrected
                                          ? "adhesion_corrected" : "absolute"));
      };
      f.set = [](Config& c, const FieldValue& v) {
        c.contact.coulomb = std::get<std::string>(v) == "adhesion_corrected"
                                ? kernels::CoulombNormalForce::AdhesionCorrected
                                : kernels::CoulombNormalForce::Absolute;
      };
      f.fallback = [](const Config&) { return FieldValue(std::string("adhesion_corrected")); };
      t.push_back(f);
    }
    return t;
  }();
  return table;
}

std::string describe_range(const Range& r) {
  std::string lo = r.lo == -kInf ? "" : fmt::format("{} {:g}", r.lo_open ? ">" : ">=", r.lo);
  std::string hi = r.hi == kInf ? "" : fmt::format("{} {:g}", r.hi_open ? "<" : "<=", r.hi);
  if (!lo.empty() && !hi.empty()) return lo + " and " + hi;
  return lo + hi;
}

std::string node_text(const toml::node& node) {
  std::ostringstream s;
  if (auto str = node.as_string()) {
    s << '"' << str->get() << '"';
  } else {
    node.visit([&s](auto&& n) { s << n; });
  }
  return s.str();
}

FieldValue read_node(const Field& f, const toml::node& node) {
  const std::string name = f.name();
  switch (f.kind) {
    case Kind::Real: {
      std::optional<double> v;
      if (auto d = node.as_floating_point()) v = d->get();
      else if (auto i = node.as_integer()) v = static_cast<double>(i->get());
      if (!v) throw ConfigError(fmt::format("config: {} = {} has the wrong type: expected a number", name, node_text(node)));
      if (!std::isfinite(*v))
        throw ConfigError(fmt::format("config: {} = {} is not finite: must be {}", name, node_text(node), describe_range(f.range)));
      const Range& r = f.range;
      const bool ok = (r.lo_open ? *v > r.lo : *v >= r.lo) && (r.hi_open ? *v < r.hi : *v <= r.hi);
      if (!ok) throw ConfigError(fmt::format("config: {} = {:g} is out of range: must be {}", name, *v, describe_range(r)));
      return *v;
    }
    case Kind::Integer: {
      auto i = node.as_integer();
      if (!i) throw ConfigError(fmt::format("config: {} = {} has the wrong type: expected an integer", name, node_text(node)));
      const auto v = i->get();
      const Range& r = f.range;
      if (static_cast<double>(v) < r.lo || static_cast<double>(v) > r.hi)
        throw ConfigError(fmt::format("config: {} = {} is out of range: must be {}", name, v, describe_range(r)));
      return v;
    }
    case Kind::Boolean: {
      auto b = node.as_boolean();
      if (!b) throw ConfigError(fmt::format("config: {} = {} has the wrong type: expected true or false", name, node_text(node)));
      return b->get();
    }
    case Kind::Text: {
      auto s = node.as_string();
      std::string allowed;
      for (const auto& c : f.choices) allowed += (allowed.empty() ? "" : ", ") + c;
      if (!s) throw ConfigError(fmt::format("config: {} = {} has the wrong type: expected one of {}", name, node_text(node), allowed));
      for (const auto& c : f.choices)
        if (s->get() == c) return c;
      throw ConfigError(fmt::format("config: {} = \"{}\" is not allowed: expected one of {}", name, s->get(), allowed));
    }
  }
  throw ConfigError("config: internal error");
}

// `sliding.mu = x` stands for mu_static = mu_dynamic = x (model.md section 6).
void expand_mu_aliases(toml::table& root) {
  for (const char* section : {"sliding", "rolling", "torsion"}) {
    auto* tab = root[section].as_table();
    if (!tab || !tab->contains("mu")) continue;
    if (tab->contains("mu_static") || tab->contains("mu_dynamic"))
      throw ConfigError(fmt::format(
          "config: {0}.mu and {0}.mu_static/{0}.mu_dynamic are both given: use either {0}.mu or the pair", section));
    toml::node* mu = tab->get("mu");
    if (!mu->is_number())
      throw ConfigError(fmt::format("config: {}.mu = {} has the wrong type: expected a number", section, node_text(*mu)));
    auto copy = [&](const char* key) {
      if (auto d = mu->as_floating_point()) tab->insert_or_assign(key, d->get());
      else tab->insert_or_assign(key, mu->as_integer()->get());
    };
    copy("mu_static");
    copy("mu_dynamic");
    tab->erase("mu");
  }
}

void apply_override(toml::table& root, const std::string& text) {
  const auto eq = text.find('=');
  const auto dot = text.find('.');
  if (eq == std::string::npos || dot == std::string::npos || dot > eq || dot == 0 || dot + 1 == eq)
    throw ConfigError(fmt::format("--set '{}': expected section.key=value", text));
  const std::string section = text.substr(0, dot);
  const std::string key = text.substr(dot + 1, eq - dot - 1);
  const std::string value = text.substr(eq + 1);
  toml::table parsed;
  try {
    parsed = toml::parse("v = " + value);
  } catch (const toml::parse_error&) {
    parsed = toml::table{{"v", value}};  // a bare word is a string
  }
  auto* tab = root[section].as_table();
  if (!tab) {
    if (root.contains(section))
      throw ConfigError(fmt::format("--set '{}': {} is not a section", text, section));
    root.insert(section, toml::table{});
    tab = root[section].as_table();
  }
  // --set sliding.mu=x must win over mu_static/mu_dynamic from the file, and vice versa.
  if (key == "mu") {
    tab->erase("mu_static");
    tab->erase("mu_dynamic");
  } else if (key == "mu_static" || key == "mu_dynamic") {
    tab->erase("mu");
  }
  tab->insert_or_assign(key, *parsed.get("v"));
}

void reject_unknown(const toml::table& root) {
  std::vector<std::string> sections;
  for (const auto& f : fields())
    if (sections.empty() || sections.back() != f.info.section) sections.push_back(f.info.section);
  auto join = [](const std::vector<std::string>& v) {
    std::string s;
    for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
    return s;
  };
  for (const auto& [k, node] : root) {
    const std::string section(k.str());
    bool known = false;
    for (const auto& s : sections) known = known || s == section;
    if (!known || !node.is_table())
      throw ConfigError(fmt::format("config: unknown {} '{}' (sections: {})", node.is_table() ? "section" : "key",
                                    section, join(sections)));
    std::vector<std::string> keys;
    for (const auto& f : fields())
      if (f.info.section == section) keys.push_back(f.info.key);
    if (section == "sliding" || section == "rolling" || section == "torsion") keys.push_back("mu");
    for (const auto& [kk, unused] : *node.as_table()) {
      (void)unused;
      const std::string key(kk.str());
      bool ok = false;
      for (const auto& x : keys) ok = ok || x == key;
      if (!ok) throw ConfigError(fmt::format("config: unknown key '{}.{}' (keys of [{}]: {})", section, key, section, join(keys)));
    }
  }
}

}  // namespace

double Config::initial_volume_fraction() const {
  const double n = static_cast<double>(particle_count());
  const double a = system.radius;
  return n * 4.0 / 3.0 * kPi * a * a * a / std::pow(system.box_length, 3);
}

std::vector<std::pair<FieldInfo, FieldValue>> config_values(const Config& config) {
  std::vector<std::pair<FieldInfo, FieldValue>> out;
  for (const auto& f : fields()) out.emplace_back(f.info, f.get(config));
  return out;
}

std::string format_value(const FieldValue& v) {
  return std::visit(
      [](const auto& x) -> std::string {
        using T = std::decay_t<decltype(x)>;
        if constexpr (std::is_same_v<T, double>) return fmt::format("{}", x);
        else if constexpr (std::is_same_v<T, bool>) return x ? "true" : "false";
        else if constexpr (std::is_same_v<T, std::string>) return "\"" + x + "\"";
        else return fmt::format("{}", x);
      },
      v);
}

std::string read_text_file(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::exists(path, ec) && !std::filesystem::is_regular_file(path, ec))
    throw ConfigError(fmt::format("cannot read config file '{}': not a regular file", path));
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(fmt::format("cannot read config file '{}': {}", path, std::strerror(errno)));
  std::ostringstream s;
  s << in.rdbuf();
  if (in.bad()) throw ConfigError(fmt::format("cannot read config file '{}'", path));
  return s.str();
}

Config parse_config(const std::string& text, const std::vector<std::string>& overrides,
                    const std::string& source) {
  toml::table root;
  try {
    root = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    throw ConfigError(fmt::format("{}:{}:{}: TOML syntax error: {}", source, e.source().begin.line,
                                  e.source().begin.column, e.description()));
  }
  expand_mu_aliases(root);
  for (const auto& o : overrides) apply_override(root, o);
  expand_mu_aliases(root);  // a --set section.mu=x arrives as mu
  reject_unknown(root);
  Config c;
  for (const auto& f : fields()) {
    const toml::node* node = root[f.info.section][f.info.key].node();
    f.set(c, node ? read_node(f, *node) : f.fallback(c));
  }
  validate(c);
  return c;
}

Config load_config(const std::string& path, const std::vector<std::string>& overrides) {
  return parse_config(read_text_file(path), overrides, path);
}

std::string to_toml(const Config& config) {
  std::string out;
  std::string section;
  for (const auto& [info, value] : config_values(config)) {
    if (info.section != section) {
      section = info.section;
      out += fmt::format("{}[{}]\n", out.empty() ? "" : "\n", section);
    }
    out += fmt::format("{} = {}", info.key, format_value(value));
    if (!info.unit.empty() && info.unit != "1") out += fmt::format("  # {}", info.unit);
    out += "\n";
  }
  return out;
}

void validate(const Config& c) {
  const auto& np = c.contact.normal;
  if (np.k1 > np.k2_hat)
    throw ConfigError(fmt::format("config: normal.k1 = {:g} must not exceed normal.k = {:g} (k1 <= k2_hat)", np.k1, np.k2_hat));
  const double spacing = c.system.box_length / static_cast<double>(c.system.n_per_side);
  if (2.0 * c.system.radius >= spacing)
    throw ConfigError(fmt::format(
        "config: system.radius = {:g} does not fit the lattice: the diameter must be < box_length/n_per_side = {:g}",
        c.system.radius, spacing));
  const double nu0 = c.initial_volume_fraction();
  if (c.growth.target_volume_fraction <= nu0)
    throw ConfigError(fmt::format(
        "config: growth.target_volume_fraction = {:g} must exceed the initial volume fraction {:.6g} "
        "(from system.n_per_side, system.radius, system.box_length)",
        c.growth.target_volume_fraction, nu0));
  const double a_max = c.system.radius * std::cbrt(c.growth.target_volume_fraction / nu0);
  const double range = 2.0 * a_max + c.neighbor.skin * a_max;
  if (range >= 0.5 * c.system.box_length)
    throw ConfigError(fmt::format(
        "config: growth.target_volume_fraction = {:g} with system.n_per_side = {} gives an interaction range "
        "{:g} (2 a_max + skin) not below half the box {:g}: use more particles or a smaller neighbor.skin",
        c.growth.target_volume_fraction, c.system.n_per_side, range, 0.5 * c.system.box_length));
  const double limit = stability_limit(c, c.system.radius);
  if (c.time.dt > 0.0 && c.time.dt >= limit)
    throw ConfigError(fmt::format(
        "config: time.dt = {:g} is above the stability limit: must be < {:.6g} (2/omega of the stiffest spring at the initial radius)",
        c.time.dt, limit));
  if (c.time.dt == 0.0) {
    const double dt = contact_duration(c, c.system.radius) / c.time.steps_per_contact;
    if (dt >= limit)
      throw ConfigError(fmt::format(
          "config: time.steps_per_contact = {:g} gives dt = {:.6g}, above the stability limit {:.6g}: use more steps per contact",
          c.time.steps_per_contact, dt, limit));
  }
}

}  // namespace swell
