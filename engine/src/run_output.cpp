#include "swell/engine/run_output.hpp"

#include <fmt/format.h>

#include <cmath>
#include <ctime>
#include <functional>
#include <random>

#include "swell/engine/simulation.hpp"

namespace swell {

const char* const kVersion = "0.1.0";

namespace {
using Getter = std::function<double(const Sample&)>;

struct SeriesDef {
  SeriesInfo info;
  enum Kind { Real, Integer, Matrix } kind;
  Getter get;                                              // Real and Integer
  std::function<const double*(const Sample&)> get_matrix;  // Matrix
};

const std::vector<SeriesDef>& defs() {
  static const std::vector<SeriesDef> d = [] {
    std::vector<SeriesDef> v;
    auto real = [&v](std::string name, std::string unit, std::string desc, Getter g) {
      v.push_back({{std::move(name), std::move(unit), std::move(desc)}, SeriesDef::Real, std::move(g), {}});
    };
    auto integer = [&v](std::string name, std::string desc, Getter g) {
      v.push_back({{std::move(name), "1", std::move(desc)}, SeriesDef::Integer, std::move(g), {}});
    };
    auto matrix = [&v](std::string name, std::string desc, std::function<const double*(const Sample&)> g) {
      v.push_back({{std::move(name), "1e8 Pa", std::move(desc)}, SeriesDef::Matrix, {}, std::move(g)});
    };
    real("time", "us", "simulated time t", [](const Sample& s) { return s.time; });
    integer("step", "time steps taken", [](const Sample& s) { return static_cast<double>(s.step); });
    integer("phase", "0 mixing, 1 growth, 2 relaxation, 3 done", [](const Sample& s) { return static_cast<double>(s.phase); });
    real("radius", "10 mm", "mean radius a", [](const Sample& s) { return s.radius; });
    real("volume_fraction", "1", "solid fraction nu", [](const Sample& s) { return s.volume_fraction; });
    real("void_ratio", "1", "void ratio e = 1/nu - 1", [](const Sample& s) { return s.void_ratio; });
    real("pressure", "1e8 Pa", "p = tr(sigma)/3 (P2)", [](const Sample& s) { return s.pressure; });
    real("pressure_static", "1e8 Pa", "contact part of p", [](const Sample& s) { return s.pressure_static; });
    real("pressure_kinetic", "1e8 Pa", "kinetic part of p", [](const Sample& s) { return s.pressure_kinetic; });
    real("pressure_dimensionless", "1", "p d / k1 with d = 2a (P3)", [](const Sample& s) { return s.pressure_dimensionless; });
    matrix("stress", "sigma (P1), static + kinetic, [row][column]", [](const Sample& s) { return s.stress.data(); });
    matrix("stress_static", "contact part of sigma", [](const Sample& s) { return s.stress_static.data(); });
    matrix("stress_kinetic", "kinetic part of sigma", [](const Sample& s) { return s.stress_kinetic.data(); });
    integer("contacts", "number of contacts N_c", [](const Sample& s) { return static_cast<double>(s.contacts); });
    real("coordination", "1", "Z = 2 N_c / N", [](const Sample& s) { return s.coordination; });
    real("coordination_nonrattler", "1", "Z* = 2 N_c* / N* without rattlers (< 4 contacts)",
         [](const Sample& s) { return s.coordination_nonrattler; });
    integer("nonrattlers", "N*, particles with at least 4 contacts", [](const Sample& s) { return static_cast<double>(s.nonrattlers); });
    real("kinetic_energy", "1e2 J", "translational kinetic energy", [](const Sample& s) { return s.kinetic_energy; });
    real("rotational_energy", "1e2 J", "rotational kinetic energy", [](const Sample& s) { return s.rotational_energy; });
    real("overlap_mean", "1", "mean delta / d_ij over contacts", [](const Sample& s) { return s.overlap_mean; });
    real("overlap_max", "1", "largest delta / d_ij", [](const Sample& s) { return s.overlap_max; });
    real("fraction_sliding", "1", "fraction of contacts at the sliding limit", [](const Sample& s) { return s.fraction_sliding; });
    real("fraction_rolling_limit", "1", "fraction of contacts at the rolling limit",
         [](const Sample& s) { return s.fraction_rolling_limit; });
    real("fraction_torsion_limit", "1", "fraction of contacts at the torsion limit",
         [](const Sample& s) { return s.fraction_torsion_limit; });
    real("fraction_adhesive", "1", "fraction of contacts with f_n < 0", [](const Sample& s) { return s.fraction_adhesive; });
    real("displacement_rms", "lattice spacing", "RMS distance from the lattice sites (G2)",
         [](const Sample& s) { return s.displacement_rms; });
    real("dt", "us", "time step of the last step", [](const Sample& s) { return s.dt; });
    return v;
  }();
  return d;
}

template <class V>
void write_with_unit(hid_t group, const char* name, const V& data, std::size_t rows, std::size_t cols,
                     const char* unit) {
  h5::write_dataset(group, name, data, rows, cols);
  h5::Handle set(H5Dopen2(group, name, H5P_DEFAULT), H5Dclose, std::string("open dataset ") + name);
  h5::write_attribute(set.get(), "unit", std::string(unit));
}

// 128 random bits from the system's entropy source, as hex.
std::string new_run_id() {
  std::random_device device;
  std::string id;
  for (int k = 0; k < 4; ++k) id += fmt::format("{:08x}", device());
  return id;
}

std::string now_utc() {
  std::time_t t = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
  return buf;
}
}  // namespace

const std::vector<SeriesInfo>& series_layout() {
  static const std::vector<SeriesInfo> layout = [] {
    std::vector<SeriesInfo> v;
    for (const auto& d : defs()) v.push_back(d.info);
    return v;
  }();
  return layout;
}

struct RunOutput::Impl {
  h5::Handle file, series_group;
  std::vector<h5::Series> series;
};

RunOutput::RunOutput(const std::string& path, const Config& config, const RunMetadata& meta)
    : impl_(std::make_unique<Impl>()) {
  impl_->file = h5::create_file(path);
  const hid_t f = impl_->file.get();
  h5::write_attribute(f, "creator", std::string("swell"));
  h5::write_attribute(f, "version", std::string(kVersion));
  h5::write_attribute(f, "created", now_utc());
  h5::write_attribute(f, "seed", static_cast<std::int64_t>(config.disorder.seed));
  h5::write_attribute(f, "config", to_toml(config));
  h5::write_attribute(f, "config_source", meta.config_source);
  h5::write_attribute(f, "config_file", meta.config_name);
  std::string overrides;
  for (const auto& o : meta.overrides) overrides += (overrides.empty() ? "" : "\n") + o;
  h5::write_attribute(f, "overrides", overrides);
  h5::write_attribute(f, "kernel", meta.kernel);
  h5::write_attribute(f, "threads", static_cast<std::int64_t>(meta.threads));
  h5::write_attribute(f, "units", std::string("time 1 us, length 10 mm, mass 1 mg"));
  run_id_ = new_run_id();
  h5::write_attribute(f, "run_id", run_id_);

  h5::Handle params = h5::create_group(f, "parameters");
  std::string section;
  h5::Handle group;
  // A plain loop variable, not a structured binding: C++17 does not let a lambda capture a
  // binding (g++ accepts it, clang rejects it).
  for (const auto& field : config_values(config)) {
    const FieldInfo& info = field.first;
    const FieldValue& value = field.second;
    if (info.section != section) {
      section = info.section;
      group = h5::create_group(params.get(), section);
    }
    std::visit(
        [&](const auto& x) {
          using T = std::decay_t<decltype(x)>;
          if constexpr (std::is_same_v<T, bool>) h5::write_attribute(group.get(), info.key, std::int64_t{x ? 1 : 0});
          else h5::write_attribute(group.get(), info.key, x);
        },
        value);
    h5::write_attribute(group.get(), info.key + "_unit", info.unit);
  }
  h5::Handle summary = h5::create_group(f, "summary");
  h5::write_attribute(summary.get(), "status", std::string("running"));

  impl_->series_group = h5::create_group(f, "series");
  for (const auto& d : defs()) {
    impl_->series.emplace_back(impl_->series_group.get(), d.info.name, d.kind == SeriesDef::Integer,
                               d.kind == SeriesDef::Matrix);
    h5::write_attribute(impl_->series.back().id(), "unit", d.info.unit);
    h5::write_attribute(impl_->series.back().id(), "description", d.info.description);
  }
  H5Fflush(f, H5F_SCOPE_GLOBAL);
}

RunOutput::RunOutput() : impl_(std::make_unique<Impl>()) {}
RunOutput::~RunOutput() = default;

std::unique_ptr<RunOutput> RunOutput::reopen(const std::string& path, std::size_t rows) {
  std::unique_ptr<RunOutput> out(new RunOutput());
  Impl& impl = *out->impl_;
  impl.file = h5::open_file_rw(path);
  const hid_t f = impl.file.get();
  out->run_id_ = h5::has_attribute(f, "run_id") ? h5::read_attribute_string(f, "run_id") : "";
  impl.series_group = h5::open_group(f, "series");
  for (const auto& d : defs()) {
    impl.series.push_back(h5::Series::open(impl.series_group.get(), d.info.name));
    if (impl.series.back().rows() < rows)
      throw h5::Hdf5Error(fmt::format("'{}': series/{} has {} rows, the checkpoint was taken after {}", path,
                                      d.info.name, impl.series.back().rows(), rows));
  }
  for (auto& series : impl.series) series.truncate(rows);
  if (h5::exists(f, "final") && H5Ldelete(f, "final", H5P_DEFAULT) < 0)
    throw h5::Hdf5Error(fmt::format("'{}': cannot remove /final", path));
  h5::Handle summary = h5::open_group(f, "summary");
  h5::write_attribute(summary.get(), "status", std::string("running"));
  h5::write_attribute(summary.get(), "message", std::string());
  out->samples_ = rows;
  H5Fflush(f, H5F_SCOPE_GLOBAL);
  return out;
}

void RunOutput::mark_resumed(const std::string& checkpoint, std::int64_t first_sample) {
  h5::write_attribute(impl_->file.get(), "resumed_from", checkpoint);
  h5::write_attribute(impl_->file.get(), "first_sample", first_sample);
}

void RunOutput::append(const Sample& s) {
  const auto& d = defs();
  for (std::size_t k = 0; k < d.size(); ++k) {
    switch (d[k].kind) {
      case SeriesDef::Real: {
        const double v = d[k].get(s);
        impl_->series[k].append(&v);
        break;
      }
      case SeriesDef::Integer: impl_->series[k].append_int(static_cast<std::int64_t>(d[k].get(s))); break;
      case SeriesDef::Matrix: impl_->series[k].append(d[k].get_matrix(s)); break;
    }
  }
  ++samples_;
  H5Fflush(impl_->file.get(), H5F_SCOPE_GLOBAL);
}

void RunOutput::finish(const Simulation& sim, const Sample& last, const std::string& status,
                       const std::string& message, double wall_seconds, double cpu_seconds) {
  const hid_t f = impl_->file.get();
  const Particles& p = sim.particles();
  const std::size_t n = p.size();
  const double L = sim.config().system.box_length;
  {
    h5::Handle fin = h5::create_group(f, "final");
    h5::write_attribute(fin.get(), "time", sim.time());
    h5::write_attribute(fin.get(), "step", static_cast<std::int64_t>(sim.step_count()));
    h5::Handle pg = h5::create_group(fin.get(), "particles");
    std::vector<std::int64_t> id(n);
    std::vector<double> pos(3 * n), unwrapped(3 * n), vel(3 * n), ang(3 * n), radius(n), mass(n);
    // In id order, whatever the order in memory (which depends on when the lists were rebuilt).
    const std::vector<std::size_t> by_id = p.index_by_id();
    for (std::size_t u = 0; u < n; ++u) {
      const std::size_t k = by_id[u];
      id[u] = p.id[k];
      const double xyz[3] = {p.x[k], p.y[k], p.z[k]};
      for (int c = 0; c < 3; ++c) {
        unwrapped[3 * u + c] = xyz[c];
        pos[3 * u + c] = xyz[c] - L * std::floor(xyz[c] / L);
      }
      vel[3 * u] = p.vx[k], vel[3 * u + 1] = p.vy[k], vel[3 * u + 2] = p.vz[k];
      ang[3 * u] = p.wx[k], ang[3 * u + 1] = p.wy[k], ang[3 * u + 2] = p.wz[k];
      radius[u] = p.radius[k];
      mass[u] = p.mass[k];
    }
    const hid_t g = pg.get();
    h5::write_dataset(g, "id", id, n);
    write_with_unit(g, "position", pos, n, 3, "10 mm");
    write_with_unit(g, "position_unwrapped", unwrapped, n, 3, "10 mm");
    write_with_unit(g, "radius", radius, n, 0, "10 mm");
    write_with_unit(g, "mass", mass, n, 0, "1 mg");
    write_with_unit(g, "velocity", vel, n, 3, "1e4 m/s");
    write_with_unit(g, "angular_velocity", ang, n, 3, "1/us");

    // Contacts: candidate pairs that touch, ids of both particles.
    const auto& pairs = sim.pairs();
    const auto& hist = sim.history();
    const auto& res = sim.pair_results();
    std::vector<std::int64_t> pair_ids;
    std::vector<double> overlap, max_overlap, normal_force, force, torque_i, torque_j, slide, roll, twist;
    for (const std::int32_t row : sim.touching_rows_in_key_order()) {
      const auto q = static_cast<std::size_t>(row);
      const auto i = static_cast<std::size_t>(pairs.first()[q]), j = static_cast<std::size_t>(pairs.second()[q]);
      pair_ids.push_back(p.id[i]);
      pair_ids.push_back(p.id[j]);
      overlap.push_back(res.overlap[q]);
      max_overlap.push_back(hist.at(kernels::kMaxOverlap, q));
      normal_force.push_back(res.at(kernels::kNormalForce, q));
      for (std::size_t c3 = 0; c3 < 3; ++c3) {
        force.push_back(res.at(kernels::kFx + c3, q));
        torque_i.push_back(res.at(kernels::kTix + c3, q));
        torque_j.push_back(res.at(kernels::kTjx + c3, q));
        slide.push_back(hist.at(kernels::kSlideX + c3, q));
        roll.push_back(hist.at(kernels::kRollX + c3, q));
        twist.push_back(hist.at(kernels::kTwistX + c3, q));
      }
    }
    const std::size_t c = overlap.size();
    h5::Handle cg = h5::create_group(fin.get(), "contacts");
    const hid_t cgh = cg.get();
    h5::write_dataset(cgh, "pair", pair_ids, c, 2);
    write_with_unit(cgh, "overlap", overlap, c, 0, "10 mm");
    write_with_unit(cgh, "max_overlap", max_overlap, c, 0, "10 mm");
    write_with_unit(cgh, "normal_force", normal_force, c, 0, "1e4 N");
    write_with_unit(cgh, "force", force, c, 3, "1e4 N");
    write_with_unit(cgh, "torque_first", torque_i, c, 3, "1e2 N m");
    write_with_unit(cgh, "torque_second", torque_j, c, 3, "1e2 N m");
    write_with_unit(cgh, "sliding_spring", slide, c, 3, "10 mm");
    write_with_unit(cgh, "rolling_spring", roll, c, 3, "10 mm");
    write_with_unit(cgh, "torsion_spring", twist, c, 3, "10 mm");
  }
  {
    h5::Handle s = h5::open_group(f, "summary");
    h5::write_attribute(s.get(), "status", status);
    h5::write_attribute(s.get(), "message", message);
    h5::write_attribute(s.get(), "steps", static_cast<std::int64_t>(sim.step_count()));
    h5::write_attribute(s.get(), "time", sim.time());
    h5::write_attribute(s.get(), "wall_time", wall_seconds);
    h5::write_attribute(s.get(), "cpu_time", cpu_seconds);
    h5::write_attribute(s.get(), "samples", static_cast<std::int64_t>(samples_));
    h5::write_attribute(s.get(), "pair_list_builds", static_cast<std::int64_t>(sim.pair_list_builds()));
    h5::write_attribute(s.get(), "neighbor_list_builds", static_cast<std::int64_t>(sim.neighbor_list_builds()));
    h5::write_attribute(s.get(), "split_steps", static_cast<std::int64_t>(sim.owner_steps()));
    h5::write_attribute(s.get(), "volume_fraction", last.volume_fraction);
    h5::write_attribute(s.get(), "void_ratio", last.void_ratio);
    h5::write_attribute(s.get(), "pressure", last.pressure);
    h5::write_attribute(s.get(), "pressure_dimensionless", last.pressure_dimensionless);
    h5::write_attribute(s.get(), "coordination", last.coordination);
    h5::write_attribute(s.get(), "coordination_nonrattler", last.coordination_nonrattler);
    h5::write_attribute(s.get(), "contacts", static_cast<std::int64_t>(last.contacts));
  }
  impl_->series.clear();
  impl_->series_group.close();
  impl_->file.close();
}

}  // namespace swell
