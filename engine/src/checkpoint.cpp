#include "swell/engine/checkpoint.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <system_error>

#include "swell/engine/hdf5_file.hpp"
#include "swell/engine/run_output.hpp"

namespace swell {
namespace {

constexpr const char* kKind = "checkpoint";

std::string now_utc() {
  std::time_t t = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
  return buf;
}

std::string join_lines(const std::vector<std::string>& lines) {
  std::string out;
  for (const auto& l : lines) out += (out.empty() ? "" : "\n") + l;
  return out;
}

std::vector<std::string> split_lines(const std::string& text) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (start < text.size()) {
    const std::size_t end = text.find('\n', start);
    out.push_back(text.substr(start, end == std::string::npos ? std::string::npos : end - start));
    if (end == std::string::npos) break;
    start = end + 1;
  }
  return out;
}

template <class V>
std::vector<double> doubles(const V& v) {
  return std::vector<double>(v.begin(), v.end());
}
template <class V>
std::vector<std::int64_t> integers(const V& v) {
  return std::vector<std::int64_t>(v.begin(), v.end());
}

// The arrays of each group, in file order, as (name, member) pairs: the writer and the reader
// walk the same lists, so the two cannot disagree on a name.
template <class P>
auto particle_arrays(P& p) {
  return std::vector<std::pair<const char*, decltype(&p.x)>>{
      {"x", &p.x},         {"y", &p.y},         {"z", &p.z},          {"vx", &p.vx},       {"vy", &p.vy},
      {"vz", &p.vz},       {"wx", &p.wx},       {"wy", &p.wy},        {"wz", &p.wz},       {"fx", &p.fx},
      {"fy", &p.fy},       {"fz", &p.fz},       {"tx", &p.tx},        {"ty", &p.ty},       {"tz", &p.tz},
      {"radius", &p.radius}, {"mass", &p.mass}, {"inv_mass", &p.inv_mass}, {"inv_inertia", &p.inv_inertia}};
}
// The blocked fields of the history and of the pair results, in file order.
const std::vector<std::pair<const char*, ContactTable::Field>>& history_fields() {
  static const std::vector<std::pair<const char*, ContactTable::Field>> fields{
      {"max_overlap", kernels::kMaxOverlap}, {"slide_x", kernels::kSlideX}, {"slide_y", kernels::kSlideY},
      {"slide_z", kernels::kSlideZ},         {"roll_x", kernels::kRollX},   {"roll_y", kernels::kRollY},
      {"roll_z", kernels::kRollZ},           {"twist_x", kernels::kTwistX}, {"twist_y", kernels::kTwistY},
      {"twist_z", kernels::kTwistZ}};
  return fields;
}
const std::vector<std::pair<const char*, PairResults::Field>>& result_fields() {
  static const std::vector<std::pair<const char*, PairResults::Field>> fields{
      {"fx", kernels::kFx},   {"fy", kernels::kFy},   {"fz", kernels::kFz},   {"tix", kernels::kTix},
      {"tiy", kernels::kTiy}, {"tiz", kernels::kTiz}, {"tjx", kernels::kTjx}, {"tjy", kernels::kTjy},
      {"tjz", kernels::kTjz}, {"normal_force", kernels::kNormalForce}};
  return fields;
}

void fsync_path(const std::string& path, int flags) {
  const int fd = ::open(path.c_str(), flags);
  if (fd < 0) throw std::system_error(errno, std::generic_category(), "open " + path + " to sync it");
  const int rc = ::fsync(fd);
  const int err = errno;
  ::close(fd);
  if (rc != 0) throw std::system_error(err, std::generic_category(), "fsync " + path);
}

void write_pair_list(hid_t f, const char* name, const PairList::State& list) {
  h5::Handle g = h5::create_group(f, name);
  h5::write_checksummed(g.get(), "first", integers(list.first));
  h5::write_checksummed(g.get(), "second", integers(list.second));
  h5::write_checksummed(g.get(), "key", integers(list.keys));  // < 2^63: ids are < 2^31
  h5::write_checksummed(g.get(), "x0", list.x0);
  h5::write_checksummed(g.get(), "y0", list.y0);
  h5::write_checksummed(g.get(), "z0", list.z0);
  h5::write_checksummed(g.get(), "r0", list.r0);
  h5::write_attribute(g.get(), "skin", list.skin);
  h5::write_attribute(g.get(), "travel", list.travel);
  h5::write_attribute(g.get(), "growth", list.growth);
  h5::write_attribute(g.get(), "r_max0", list.r_max0);
  h5::write_attribute(g.get(), "builds", static_cast<std::int64_t>(list.builds));
}

void write_contents(const std::string& path, const SimulationState& s, const Config& config,
                    const CheckpointRun& run) {
  h5::Handle file = h5::create_checksummed_file(path);
  const hid_t f = file.get();
  h5::write_attribute_fixed(f, "creator", "swell");
  h5::write_attribute_fixed(f, "kind", kKind);
  h5::write_attribute_fixed(f, "version", kVersion);
  h5::write_attribute_fixed(f, "created", now_utc());
  h5::write_attribute_fixed(f, "config_file", run.config_file);
  {
    // Texts of any length as checksummed datasets (see write_attribute_fixed).
    h5::Handle g = h5::create_group(f, "text");
    h5::write_checksummed_text(g.get(), "config_source", run.config_source);
    h5::write_checksummed_text(g.get(), "overrides", join_lines(run.overrides));
    h5::write_checksummed_text(g.get(), "config", to_toml(config));
  }
  h5::write_attribute(f, "seed", static_cast<std::int64_t>(config.disorder.seed));
  h5::write_attribute_fixed(f, "kernel", run.kernel);

  {
    h5::Handle g = h5::create_group(f, "simulation");
    h5::write_attribute(g.get(), "time", s.time);
    h5::write_attribute(g.get(), "step", static_cast<std::int64_t>(s.steps));
    h5::write_attribute(g.get(), "dt", s.dt);
    h5::write_attribute(g.get(), "phase", static_cast<std::int64_t>(s.phase));
    h5::write_attribute(g.get(), "phase_start", s.phase_start);
    h5::write_attribute(g.get(), "volume_fraction", s.volume_fraction);
    h5::write_attribute(g.get(), "min_radius", s.min_radius);
    h5::write_attribute(g.get(), "next_reorder_step", static_cast<std::int64_t>(s.next_reorder_step));
    h5::write_attribute(g.get(), "reorders", static_cast<std::int64_t>(s.reorders));
  }
  {
    h5::Handle g = h5::create_group(f, "particles");
    h5::write_checksummed(g.get(), "id", integers(s.particles.id));
    for (const auto& [name, array] : particle_arrays(s.particles)) h5::write_checksummed(g.get(), name, doubles(*array));
  }
  write_pair_list(f, "pair_list", s.pairs);
  write_pair_list(f, "neighbor_list", s.neighbors);
  {
    h5::Handle g = h5::create_group(f, "history");
    h5::write_attribute(g.get(), "keyed_apart", std::int64_t{s.history_keyed_apart ? 1 : 0});
    h5::write_checksummed(g.get(), "key", integers(s.history_keys));
    for (const auto& [name, field] : history_fields()) h5::write_checksummed(g.get(), name, s.history.column(field));
  }
  {
    h5::Handle g = h5::create_group(f, "pair_results");
    for (const auto& [name, field] : result_fields()) h5::write_checksummed(g.get(), name, s.results.column(field));
    h5::write_checksummed(g.get(), "overlap", doubles(s.results.overlap));
    h5::write_checksummed(g.get(), "flags", integers(s.results.flags));
  }
  {
    h5::Handle g = h5::create_group(f, "runner");
    h5::write_attribute(g.get(), "next_sample", run.runner.next_sample);
    h5::write_attribute(g.get(), "samples", static_cast<std::int64_t>(run.runner.samples));
    h5::write_attribute(g.get(), "next_checkpoint", run.runner.next_checkpoint);
    h5::write_attribute(g.get(), "wall_seconds", run.runner.wall_seconds);
    h5::write_attribute(g.get(), "cpu_seconds", run.runner.cpu_seconds);
    h5::write_attribute(g.get(), "checkpoint_interval", run.checkpoint_interval);
    h5::write_attribute_fixed(g.get(), "output_path", run.output_path);
    h5::write_attribute_fixed(g.get(), "output_run_id", run.output_run_id);
    h5::write_attribute(g.get(), "output_first_sample", static_cast<std::int64_t>(run.output_first_sample));
  }
  if (H5Fflush(f, H5F_SCOPE_GLOBAL) < 0) throw h5::Hdf5Error(fmt::format("HDF5: cannot flush '{}'", path));
  file.close();
}

// Reads one checkpoint, turning every failure into a CheckpointError that names the file.
class Reader {
 public:
  explicit Reader(std::string path) : path_(std::move(path)) {}

  [[noreturn]] void fail(const std::string& what) const {
    throw CheckpointError(fmt::format("checkpoint '{}': {}", path_, what));
  }
  void require(bool ok, const std::string& what) const {
    if (!ok) fail(what);
  }

  h5::Handle group(hid_t parent, const std::string& name) const {
    require(h5::exists(parent, name), fmt::format("group /{} is missing", name));
    return h5::open_group(parent, name);
  }
  std::string where(const std::string& group, const std::string& name) const {
    return group.empty() ? "/" + name : "/" + group + "/" + name;
  }

  double attr_double(hid_t object, const std::string& group, const std::string& name) const {
    require(h5::has_attribute(object, name), fmt::format("attribute {} is missing", where(group, name)));
    const double v = h5::read_attribute_double(object, name);
    require(std::isfinite(v), fmt::format("attribute {} = {} is not finite", where(group, name), v));
    return v;
  }
  std::int64_t attr_int(hid_t object, const std::string& group, const std::string& name) const {
    require(h5::has_attribute(object, name), fmt::format("attribute {} is missing", where(group, name)));
    return h5::read_attribute_int(object, name);
  }
  // Only fixed-length strings: a variable-length one would be read from the unchecked global
  // heap, where a damaged length makes the HDF5 library read out of bounds.
  std::string attr_string(hid_t object, const std::string& group, const std::string& name) const {
    require(h5::has_attribute(object, name), fmt::format("attribute {} is missing", where(group, name)));
    h5::Handle attr(H5Aopen(object, name.c_str(), H5P_DEFAULT), H5Aclose, "open attribute " + name);
    h5::Handle type(H5Aget_type(attr.get()), H5Tclose, "type of attribute " + name);
    require(H5Tget_class(type.get()) == H5T_STRING && H5Tis_variable_str(type.get()) == 0,
            fmt::format("attribute {} is not a fixed-length string", where(group, name)));
    return h5::read_attribute_string(object, name);
  }
  std::string string_data(hid_t g, const std::string& group, const std::string& name) const {
    check_shape(g, group, name, -1);
    return h5::read_text(g, name);
  }

  // A 1-D dataset of `rows` values (any length when rows < 0).
  void check_shape(hid_t g, const std::string& group, const std::string& name, std::int64_t rows) const {
    require(h5::exists(g, name), fmt::format("dataset {} is missing", where(group, name)));
    const auto shape = h5::dataset_shape(g, name);
    require(shape.size() == 1, fmt::format("dataset {} has rank {}, expected 1", where(group, name), shape.size()));
    require(rows < 0 || shape[0] == static_cast<hsize_t>(rows),
            fmt::format("dataset {} has {} rows, expected {}", where(group, name), shape[0], rows));
  }
  std::vector<double> reals(hid_t g, const std::string& group, const std::string& name, std::int64_t rows) const {
    check_shape(g, group, name, rows);
    std::vector<double> v = h5::read_dataset_double(g, name);
    for (std::size_t k = 0; k < v.size(); ++k)
      require(std::isfinite(v[k]), fmt::format("{}[{}] = {} is not finite", where(group, name), k, v[k]));
    return v;
  }
  std::vector<std::int64_t> ints(hid_t g, const std::string& group, const std::string& name, std::int64_t rows) const {
    check_shape(g, group, name, rows);
    return h5::read_dataset_int(g, name);
  }
  template <class Dest>
  void reals_into(Dest& dest, hid_t g, const std::string& group, const std::string& name, std::int64_t rows) const {
    const std::vector<double> v = reals(g, group, name, rows);
    dest.assign(v.begin(), v.end());
  }
  Checkpoint read() const;
  // A pair list's state, checked against the particles' ids.
  PairList::State pair_list(hid_t f, const std::string& name, const aligned_vector<std::int32_t>& id) const;

 private:
  std::string path_;
};

PairList::State Reader::pair_list(hid_t f, const std::string& name, const aligned_vector<std::int32_t>& id) const {
  PairList::State list;
  const auto n = static_cast<std::int64_t>(id.size());
  {
    h5::Handle g = group(f, name);
    const hid_t h = g.get();
    const auto keys = ints(h, name, "key", -1);
    const auto m = static_cast<std::int64_t>(keys.size());
    const auto first = ints(h, name, "first", m);
    const auto second = ints(h, name, "second", m);
    for (std::size_t q = 0; q < keys.size(); ++q) {
      require(first[q] >= 0 && first[q] < n && second[q] >= 0 && second[q] < n,
              fmt::format("/{}: pair {} indexes particles {} and {}, outside 0..{}", name, q, first[q], second[q], n - 1));
      const auto id_i = id[static_cast<std::size_t>(first[q])], id_j = id[static_cast<std::size_t>(second[q])];
      require(id_i < id_j && keys[q] == static_cast<std::int64_t>(pair_key(id_i, id_j)),
              fmt::format("/{}: key of pair {} does not match its particles' ids", name, q));
      require(q == 0 || keys[q - 1] < keys[q], fmt::format("/{}/key is not strictly increasing at {}", name, q));
    }
    list.keys.assign(keys.begin(), keys.end());
    list.first.assign(first.begin(), first.end());
    list.second.assign(second.begin(), second.end());
    list.x0 = reals(h, name, "x0", n);
    list.y0 = reals(h, name, "y0", n);
    list.z0 = reals(h, name, "z0", n);
    list.r0 = reals(h, name, "r0", n);
    for (std::size_t k = 0; k < list.r0.size(); ++k)
      require(list.r0[k] > 0.0, fmt::format("/{}/r0[{}] = {} is not positive", name, k, list.r0[k]));
    list.skin = attr_double(h, name, "skin");
    list.travel = attr_double(h, name, "travel");
    list.growth = attr_double(h, name, "growth");
    list.r_max0 = attr_double(h, name, "r_max0");
    list.builds = attr_int(h, name, "builds");
    require(list.skin > 0.0 && list.travel >= 0.0 && list.growth >= 1.0 && list.r_max0 > 0.0 &&
                list.builds >= 1,
            fmt::format("/{}: skin {}, travel {}, growth {}, r_max0 {}, builds {} are out of range", name, list.skin, list.travel, list.growth, list.r_max0, list.builds));
  }
  return list;
}

Checkpoint Reader::read() const {
  require(std::filesystem::is_regular_file(path_), "no such file");
  h5::Handle file;
  try {
    file = h5::open_file(path_);
  } catch (const h5::Hdf5Error&) {
    fail("not an HDF5 file, or truncated or damaged beyond opening");
  }
  const hid_t f = file.get();
  Checkpoint c;
  if (!h5::has_attribute(f, "kind"))
    fail(h5::exists(f, "series") && h5::has_attribute(f, "creator")
             ? "a swell output file, not a checkpoint (checkpoints end in .checkpoint.h5)"
             : "not a swell checkpoint (no kind = \"checkpoint\" attribute)");
  require(attr_string(f, "", "kind") == kKind && h5::has_attribute(f, "creator") &&
              attr_string(f, "", "creator") == "swell",
          "not a swell checkpoint (kind or creator attribute differs)");
  c.version = attr_string(f, "", "version");
  require(c.version == kVersion, fmt::format("written by swell {}, this is swell {}; a checkpoint continues only "
                                             "with the version that wrote it (run that version, or start again)",
                                             c.version, kVersion));
  c.created = attr_string(f, "", "created");
  CheckpointRun& run = c.run;
  run.config_file = attr_string(f, "", "config_file");
  h5::Handle text = group(f, "text");
  run.config_source = string_data(text.get(), "text", "config_source");
  run.overrides = split_lines(string_data(text.get(), "text", "overrides"));
  run.kernel = attr_string(f, "", "kernel");
  try {
    c.config = parse_config(run.config_source, run.overrides, run.config_file);
    c.kernel = parse_kernel_kind(run.kernel);
  } catch (const ConfigError& e) {
    fail(fmt::format("its configuration is not valid: {}", e.what()));
  }
  require(to_toml(c.config) == string_data(text.get(), "text", "config"),
          "its configuration reads differently in this build (the stored effective config differs)");

  SimulationState& s = c.state;
  const std::int64_t n = c.config.particle_count();
  {
    h5::Handle g = group(f, "simulation");
    const hid_t h = g.get();
    s.time = attr_double(h, "simulation", "time");
    s.steps = attr_int(h, "simulation", "step");
    s.dt = attr_double(h, "simulation", "dt");
    const std::int64_t phase = attr_int(h, "simulation", "phase");
    require(phase >= 0 && phase <= 3, fmt::format("/simulation/phase = {} is not 0-3", phase));
    s.phase = static_cast<Phase>(phase);
    s.phase_start = attr_double(h, "simulation", "phase_start");
    s.volume_fraction = attr_double(h, "simulation", "volume_fraction");
    s.min_radius = attr_double(h, "simulation", "min_radius");
    s.next_reorder_step = attr_int(h, "simulation", "next_reorder_step");
    s.reorders = attr_int(h, "simulation", "reorders");
    require(s.time >= 0.0 && s.steps >= 0 && s.dt >= 0.0 && s.phase_start >= 0.0 && s.phase_start <= s.time,
            fmt::format("/simulation: time {}, step {}, dt {}, phase start {} are inconsistent", s.time, s.steps,
                        s.dt, s.phase_start));
    require(s.volume_fraction > 0.0 && s.volume_fraction < 1.0,
            fmt::format("/simulation/volume_fraction = {} is not in (0, 1)", s.volume_fraction));
    require(s.min_radius > 0.0, fmt::format("/simulation/min_radius = {} is not positive", s.min_radius));
    require(s.reorders >= 0 && s.next_reorder_step >= 0, "/simulation: negative re-ordering counters");
  }
  {
    h5::Handle g = group(f, "particles");
    const auto id = ints(g.get(), "particles", "id", n);
    s.particles.id.assign(id.begin(), id.end());
    for (const auto& [name, array] : particle_arrays(s.particles))
      reals_into(*array, g.get(), "particles", name, n);
    if (const auto bad = s.particles.first_bad_particle()) {
      const std::size_t k = bad->index;
      if (bad->bad_id())
        fail(fmt::format("/particles/id is not a permutation of 0..{} (id[{}] = {})", n - 1, k, id[k]));
      fail(fmt::format("/particles/{}[{}] = {} is not positive", bad->property, k, bad->value));
    }
  }
  s.pairs = pair_list(f, "pair_list", s.particles.id);
  // A checkpoint of a build with one list: the pair list serves as the neighbour list (its own
  // skin bounds it), so the next pair-list rebuild finds the neighbours from cells.
  s.neighbors = h5::exists(f, "neighbor_list") ? pair_list(f, "neighbor_list", s.particles.id) : s.pairs;
  const auto m = static_cast<std::int64_t>(s.pairs.keys.size());
  {
    h5::Handle g = group(f, "history");
    const hid_t h = g.get();
    const std::int64_t apart = attr_int(h, "history", "keyed_apart");
    require(apart == 0 || apart == 1, "/history/keyed_apart is not 0 or 1");
    s.history_keyed_apart = apart == 1;
    const auto keys = ints(h, "history", "key", s.history_keyed_apart ? -1 : 0);
    for (std::size_t q = 0; q < keys.size(); ++q)
      require(keys[q] >= 0 && (q == 0 || keys[q - 1] < keys[q]),
              fmt::format("/history/key is not strictly increasing at {}", q));
    s.history_keys.assign(keys.begin(), keys.end());
    const std::int64_t rows = s.history_keyed_apart ? static_cast<std::int64_t>(keys.size()) : m;
    s.history.resize(static_cast<std::size_t>(rows));
    for (const auto& [name, field] : history_fields()) s.history.set_column(field, reals(h, "history", name, rows));
    for (std::size_t q = 0; q < s.history.size(); ++q)
      require(s.history.at(kernels::kMaxOverlap, q) >= 0.0, fmt::format("/history/max_overlap[{}] is negative", q));
  }
  {
    h5::Handle g = group(f, "pair_results");
    const hid_t h = g.get();
    s.results.resize(static_cast<std::size_t>(m));
    for (const auto& [name, field] : result_fields()) s.results.set_column(field, reals(h, "pair_results", name, m));
    reals_into(s.results.overlap, h, "pair_results", "overlap", m);
    const auto flags = ints(h, "pair_results", "flags", m);
    for (std::size_t q = 0; q < flags.size(); ++q)
      require(flags[q] >= 0 && flags[q] <= 255, fmt::format("/pair_results/flags[{}] = {} is not a flag byte", q, flags[q]));
    s.results.flags.assign(flags.begin(), flags.end());
  }
  {
    h5::Handle g = group(f, "runner");
    const hid_t h = g.get();
    run.runner.next_sample = attr_double(h, "runner", "next_sample");
    run.runner.samples = attr_int(h, "runner", "samples");
    run.runner.next_checkpoint = attr_double(h, "runner", "next_checkpoint");
    run.runner.wall_seconds = attr_double(h, "runner", "wall_seconds");
    // Checkpoints written before cpu_seconds existed continue with the time counted from here.
    run.runner.cpu_seconds = h5::has_attribute(h, "cpu_seconds") ? attr_double(h, "runner", "cpu_seconds") : 0.0;
    run.checkpoint_interval = attr_double(h, "runner", "checkpoint_interval");
    run.output_path = attr_string(h, "runner", "output_path");
    run.output_run_id = attr_string(h, "runner", "output_run_id");
    run.output_first_sample = attr_int(h, "runner", "output_first_sample");
    require(run.runner.samples >= 1 && run.runner.next_sample > s.time && run.runner.wall_seconds >= 0.0 &&
                run.runner.cpu_seconds >= 0.0 && run.checkpoint_interval > 0.0 && run.output_first_sample >= 0 &&
                run.output_first_sample <= run.runner.samples,
            "/runner: sampling state out of range");
  }
  return c;
}

}  // namespace

void write_checkpoint(const std::string& path, const Simulation& sim, const CheckpointRun& run) {
  const std::string tmp = path + ".tmp";
  try {
    write_contents(tmp, sim.export_state(), sim.config(), run);
    fsync_path(tmp, O_RDONLY);
    if (std::rename(tmp.c_str(), path.c_str()) != 0)
      throw std::system_error(errno, std::generic_category(), "rename " + tmp + " to " + path);
  } catch (...) {
    std::remove(tmp.c_str());
    throw;
  }
  // The rename itself is durable once the directory is synced.
  const std::filesystem::path dir = std::filesystem::absolute(path).parent_path();
  fsync_path(dir.string(), O_RDONLY | O_DIRECTORY);
}

Checkpoint read_checkpoint(const std::string& path) {
  h5::silence_errors();
  const Reader reader(path);
  try {
    return reader.read();
  } catch (const CheckpointError&) {
    throw;
  } catch (const std::bad_alloc&) {
    reader.fail("a dataset is too large to read (damaged file?)");
  } catch (const std::exception& e) {
    reader.fail(fmt::format("damaged or truncated ({})", e.what()));
  }
}

Simulation restore_simulation(const Checkpoint& c) {
  try {
    return Simulation::from_state(c.config, c.kernel, c.state);
  } catch (const std::exception& e) {
    throw CheckpointError(fmt::format("checkpoint: cannot continue from it: {}", e.what()));
  }
}

double default_checkpoint_interval(const Config& c) {
  const double growth =
      std::log(c.growth.target_volume_fraction / c.initial_volume_fraction()) / (3.0 * c.growth.rate);
  return (c.disorder.duration + std::max(0.0, growth) + c.relaxation.duration) / 20.0;
}

std::string default_checkpoint_path(const std::string& output_path) {
  const std::string suffix = ".h5";
  if (output_path.size() > suffix.size() &&
      output_path.compare(output_path.size() - suffix.size(), suffix.size(), suffix) == 0)
    return output_path.substr(0, output_path.size() - suffix.size()) + ".checkpoint.h5";
  return output_path + ".checkpoint.h5";
}

}  // namespace swell
