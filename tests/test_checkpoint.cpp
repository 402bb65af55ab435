// Checkpoints in process: the state round trip is exact, a run split at a checkpoint equals the
// run that never stopped (series and final state, bitwise), and every kind of bad checkpoint is
// refused with a CheckpointError that says what is wrong.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "h5_compare.hpp"
#include "swell/engine/checkpoint.hpp"
#include "swell/engine/hdf5_file.hpp"
#include "swell/engine/run_output.hpp"
#include "swell/engine/runner.hpp"

namespace fs = std::filesystem;
using ::testing::HasSubstr;

namespace {

fs::path scratch() {
  fs::path dir = fs::temp_directory_path() / ("swell_checkpoint_" + std::to_string(getpid()));
  fs::create_directories(dir);
  return dir;
}

// N = 64 growing a thousand times faster than the study to nu = 0.65, then a short relaxation:
// ~6000 steps in a fraction of a second, with adhesive, sliding and rolling contacts.
const std::vector<std::string> kCase = {
    "system.n_per_side=4",       "system.box_length=0.008333333333333333", "growth.rate=20",
    "growth.target_volume_fraction=0.65", "disorder.speed=0.3", "output.interval=0.0005",
    "relaxation.duration=0.02"};

swell::CheckpointRun run_info(const std::string& output) {
  swell::CheckpointRun r;
  r.config_source = "";
  r.config_file = "case.toml";
  r.overrides = kCase;
  r.kernel = "simd";
  r.checkpoint_interval = 0.004;
  r.output_path = output;
  return r;
}

swell::RunMetadata meta() { return {"", "case.toml", kCase, "simd", 1}; }

swell::Config config() { return swell::parse_config("", kCase); }

// An uninterrupted run into `path`; checkpoints, when `checkpoint` is given, at every interval.
swell::RunResult run_to_end(const std::string& path, const std::string& checkpoint = "",
                            std::function<void(int)> after_checkpoint = {}) {
  swell::Simulation sim(config());
  swell::RunOutput out(path, sim.config(), meta());
  swell::CheckpointRun info = run_info(path);
  info.output_run_id = out.run_id();
  swell::RunOptions options;
  int count = 0;
  if (!checkpoint.empty()) {
    options.checkpoint_interval = info.checkpoint_interval;
    options.on_checkpoint = [&](const swell::Simulation& s, const swell::RunnerState& state) {
      info.runner = state;
      swell::write_checkpoint(checkpoint, s, info);
      if (after_checkpoint) after_checkpoint(++count);
    };
  }
  return run(sim, &out, options);
}

// Continues `checkpoint` in the file it names (rows after it dropped), to the end.
swell::RunResult resume_in_place(const std::string& checkpoint) {
  const swell::Checkpoint c = swell::read_checkpoint(checkpoint);
  swell::Simulation sim = swell::restore_simulation(c);
  auto out = swell::RunOutput::reopen(c.run.output_path,
                                      static_cast<std::size_t>(c.run.runner.samples - c.run.output_first_sample));
  swell::RunOptions options;
  options.resume = &c.run.runner;
  return run(sim, out.get(), options);
}

std::string fresh(const std::string& name) {
  const fs::path p = scratch() / name;
  fs::remove(p);
  return p.string();
}

template <class V>
bool same_bits(const V& a, const V& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(a[0])) == 0);
}

// A pair list's state, equal bitwise.
void expect_same_list(const swell::PairList::State& a, const swell::PairList::State& b) {
  EXPECT_EQ(a.keys, b.keys);
  EXPECT_EQ(a.first, b.first);
  EXPECT_EQ(a.second, b.second);
  EXPECT_TRUE(same_bits(a.x0, b.x0) && same_bits(a.y0, b.y0) &&
              same_bits(a.z0, b.z0) && same_bits(a.r0, b.r0));
  EXPECT_EQ(a.skin, b.skin);
  EXPECT_EQ(a.travel, b.travel);
  EXPECT_EQ(a.growth, b.growth);
  EXPECT_EQ(a.r_max0, b.r_max0);
  EXPECT_EQ(a.builds, b.builds);
}

// Every array and scalar of two states equal bitwise.
void expect_same_state(const swell::SimulationState& a, const swell::SimulationState& b) {
  const auto& p = a.particles;
  const auto& q = b.particles;
  for (auto m : {&swell::Particles::x, &swell::Particles::y, &swell::Particles::z, &swell::Particles::vx,
                 &swell::Particles::vy, &swell::Particles::vz, &swell::Particles::wx, &swell::Particles::wy,
                 &swell::Particles::wz, &swell::Particles::fx, &swell::Particles::fy, &swell::Particles::fz,
                 &swell::Particles::tx, &swell::Particles::ty, &swell::Particles::tz, &swell::Particles::radius,
                 &swell::Particles::mass, &swell::Particles::inv_mass, &swell::Particles::inv_inertia})
    EXPECT_TRUE(same_bits(p.*m, q.*m));
  EXPECT_TRUE(same_bits(p.id, q.id));
  expect_same_list(a.pairs, b.pairs);
  expect_same_list(a.neighbors, b.neighbors);
  ASSERT_EQ(a.history.size(), b.history.size());
  ASSERT_EQ(a.results.size(), b.results.size());
  for (std::size_t f = 0; f < swell::kernels::kBlockFields; ++f) {
    EXPECT_TRUE(same_bits(a.history.column(f), b.history.column(f))) << "history field " << f;
    EXPECT_TRUE(same_bits(a.results.column(f), b.results.column(f))) << "result field " << f;
  }
  EXPECT_TRUE(same_bits(a.results.overlap, b.results.overlap));
  EXPECT_TRUE(same_bits(a.results.flags, b.results.flags));
  EXPECT_EQ(a.history_keys, b.history_keys);
  EXPECT_EQ(a.history_keyed_apart, b.history_keyed_apart);
  EXPECT_EQ(a.next_reorder_step, b.next_reorder_step);
  EXPECT_EQ(a.reorders, b.reorders);
  EXPECT_EQ(a.phase, b.phase);
  EXPECT_EQ(a.time, b.time);
  EXPECT_EQ(a.phase_start, b.phase_start);
  EXPECT_EQ(a.dt, b.dt);
  EXPECT_EQ(a.volume_fraction, b.volume_fraction);
  EXPECT_EQ(a.min_radius, b.min_radius);
  EXPECT_EQ(a.steps, b.steps);
}

// A simulation part way through the growth, with contacts.
swell::Simulation advanced(double until_nu = 0.6) {
  swell::Simulation sim(config());
  while (sim.volume_fraction() < until_nu) sim.step();
  return sim;
}

}  // namespace

TEST(Checkpoint, StateRoundTripIsBitwise) {
  swell::Simulation sim = advanced();
  ASSERT_GT(sim.sample().contacts, 20);
  const std::string path = fresh("roundtrip.checkpoint.h5");
  swell::CheckpointRun info = run_info("out.h5");
  info.runner.samples = 3;
  info.runner.next_sample = sim.time() + 1.0;
  info.runner.wall_seconds = 2.5;
  info.runner.cpu_seconds = 1.25;
  swell::write_checkpoint(path, sim, info);
  EXPECT_FALSE(fs::exists(path + ".tmp")) << "the temporary file is renamed, not left behind";
  const swell::Checkpoint c = swell::read_checkpoint(path);
  expect_same_state(sim.export_state(), c.state);
  EXPECT_EQ(c.run.overrides, kCase);
  EXPECT_EQ(c.run.runner.samples, 3);
  EXPECT_EQ(c.run.runner.wall_seconds, 2.5);
  EXPECT_EQ(c.run.runner.cpu_seconds, 1.25);
  EXPECT_EQ(c.version, swell::kVersion);
  // The restored simulation and the original take the same next steps, bitwise.
  swell::Simulation restored = swell::restore_simulation(c);
  for (int k = 0; k < 500; ++k) {
    sim.step();
    restored.step();
  }
  expect_same_state(sim.export_state(), restored.export_state());
}

TEST(Checkpoint, WithoutTheNeighbourListTheRunContinuesBitwise) {
  // An older build's checkpoint has no /neighbor_list: the pair list stands in for it, which
  // changes when lists are rebuilt but no bit of the trajectory.
  swell::Simulation sim = advanced();
  const std::string path = fresh("one_list.checkpoint.h5");
  swell::CheckpointRun info = run_info("out.h5");
  info.runner.samples = 1;
  info.runner.next_sample = sim.time() + 1.0;
  info.runner.cpu_seconds = 1.25;
  swell::write_checkpoint(path, sim, info);
  {
    swell::h5::Handle f = swell::h5::open_file_rw(path);
    ASSERT_GE(H5Ldelete(f.get(), "neighbor_list", H5P_DEFAULT), 0);
    // nor the runner's processor time: counted from the resumed process on
    swell::h5::Handle runner = swell::h5::open_group(f.get(), "runner");
    ASSERT_GE(H5Adelete(runner.get(), "cpu_seconds"), 0);
  }
  const swell::Checkpoint c = swell::read_checkpoint(path);
  EXPECT_EQ(c.run.runner.cpu_seconds, 0.0);
  expect_same_list(c.state.neighbors, c.state.pairs);
  swell::Simulation restored = swell::restore_simulation(c);
  const std::int64_t builds = restored.neighbor_list_builds();
  for (int k = 0; k < 2000; ++k) {
    sim.step();
    restored.step();
  }
  EXPECT_GT(restored.neighbor_list_builds(), builds) << "the stand-in was replaced from cells";
  const swell::Particles& p = sim.particles();
  const swell::Particles& q = restored.particles();
  const std::vector<std::size_t> in_p = p.index_by_id(), in_q = q.index_by_id();
  for (std::size_t k = 0; k < p.size(); ++k) {
    ASSERT_EQ(p.x[in_p[k]], q.x[in_q[k]]) << "id " << k;
    ASSERT_EQ(p.vz[in_p[k]], q.vz[in_q[k]]);
    ASSERT_EQ(p.wy[in_p[k]], q.wy[in_q[k]]);
    ASSERT_EQ(p.fx[in_p[k]], q.fx[in_q[k]]);
  }
  EXPECT_EQ(sim.sample().pressure, restored.sample().pressure);
  std::filesystem::remove(path);
}

TEST(Checkpoint, SplitRunEqualsUninterruptedRunBitwise) {
  const std::string whole = fresh("whole.h5"), split = fresh("split.h5");
  const std::string checkpoint = fresh("split.checkpoint.h5"), kept = fresh("kept.checkpoint.h5");
  ASSERT_EQ(run_to_end(whole).status, "completed");
  // The split run writes checkpoints (which must not change it); we keep the 8th (mid-growth,
  // after contacts formed) and, after the run completed, continue from it in the same file:
  // the rows written after the checkpoint are dropped and computed again.
  const auto result = run_to_end(split, checkpoint, [&](int count) {
    if (count == 8) fs::copy_file(checkpoint, kept, fs::copy_options::overwrite_existing);
  });
  ASSERT_EQ(result.status, "completed");
  ASSERT_TRUE(fs::exists(kept));
  swell_test::expect_same_run(whole, split);  // checkpoints do not perturb the run
  const swell::Checkpoint c = swell::read_checkpoint(kept);
  EXPECT_EQ(c.state.phase, swell::Phase::Growth);
  // One thread: the processor time counted so far is at most the wall time (the clocks' 1 ms
  // of slack aside), and is not nothing after eight checkpoints of stepping.
  EXPECT_GT(c.run.runner.cpu_seconds, 0.0);
  EXPECT_LE(c.run.runner.cpu_seconds, c.run.runner.wall_seconds + 1e-3);
  const swell::RunResult resumed = resume_in_place(kept);
  ASSERT_EQ(resumed.status, "completed");
  swell_test::expect_same_run(whole, split);
  // Both times go on from the checkpoint's, into the file's summary.
  EXPECT_GT(resumed.cpu_seconds, c.run.runner.cpu_seconds);
  EXPECT_GT(resumed.wall_seconds, c.run.runner.wall_seconds);
  {
    swell::h5::Handle f = swell::h5::open_file(split);
    swell::h5::Handle summary = swell::h5::open_group(f.get(), "summary");
    EXPECT_EQ(swell::h5::read_attribute_double(summary.get(), "cpu_time"), resumed.cpu_seconds);
    EXPECT_EQ(swell::h5::read_attribute_double(summary.get(), "wall_time"), resumed.wall_seconds);
  }
  // The part after the checkpoint exercised every kind of contact.
  swell::h5::Handle f = swell::h5::open_file(whole);
  const auto time = swell::h5::read_dataset_double(f.get(), "series/time");
  for (const char* name : {"fraction_sliding", "fraction_rolling_limit", "fraction_adhesive"}) {
    const auto v = swell::h5::read_dataset_double(f.get(), std::string("series/") + name);
    double largest = 0.0;
    for (std::size_t k = 0; k < v.size(); ++k)
      if (time[k] > c.state.time) largest = std::max(largest, v[k]);
    EXPECT_GT(largest, 0.0) << name << " after the checkpoint";
  }
}

TEST(Checkpoint, StopSignalWritesCheckpointAndResumeDropsTheExtraRow) {
  const std::string whole = fresh("whole_sig.h5"), split = fresh("split_sig.h5");
  const std::string checkpoint = fresh("split_sig.checkpoint.h5");
  ASSERT_EQ(run_to_end(whole).status, "completed");
  std::atomic<int> stop{0};
  {
    swell::Simulation sim(config());
    swell::RunOutput out(split, sim.config(), meta());
    swell::CheckpointRun info = run_info(split);
    info.output_run_id = out.run_id();
    swell::RunOptions options;
    options.stop_signal = &stop;
    options.checkpoint_interval = 1e9;  // only the one at the signal
    options.on_checkpoint = [&](const swell::Simulation& s, const swell::RunnerState& state) {
      info.runner = state;
      swell::write_checkpoint(checkpoint, s, info);
    };
    // Stop between two samples, once contacts exist.
    int steps = 0;
    options.on_sample = [&](const swell::Sample& s) {
      if (s.contacts > 10 && ++steps == 3) stop = 2;
    };
    const auto r = run(sim, &out, options);
    ASSERT_EQ(r.status, "interrupted");
    EXPECT_EQ(r.signal, 2);
  }
  ASSERT_TRUE(fs::exists(checkpoint));
  const swell::Checkpoint c = swell::read_checkpoint(checkpoint);
  ASSERT_EQ(resume_in_place(checkpoint).status, "completed");
  swell_test::expect_same_run(whole, split);
}

// ---------------------------------------------------------------------------------------------
// Bad checkpoints: each refused with a CheckpointError naming the problem.

class BadCheckpoint : public ::testing::Test {
 protected:
  void SetUp() override {
    path_ = fresh("bad.checkpoint.h5");
    swell::Simulation sim = advanced(0.5);
    swell::CheckpointRun info = run_info("out.h5");
    info.runner.samples = 2;
    info.runner.next_sample = sim.time() + 1.0;
    swell::write_checkpoint(path_, sim, info);
  }
  void expect_refused(const std::string& message) {
    try {
      swell::read_checkpoint(path_);
      ADD_FAILURE() << "accepted";
    } catch (const swell::CheckpointError& e) {
      EXPECT_THAT(e.what(), HasSubstr(message));
      EXPECT_THAT(e.what(), HasSubstr(path_));
      EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << "one line";
    }
  }
  // Replaces a dataset by `data`.
  template <class V>
  void replace(const std::string& group, const std::string& name, const V& data) {
    swell::h5::Handle f = swell::h5::open_file_rw(path_);
    swell::h5::Handle g = swell::h5::open_group(f.get(), group);
    ASSERT_GE(H5Ldelete(g.get(), name.c_str(), H5P_DEFAULT), 0);
    swell::h5::write_dataset(g.get(), name, data, data.size());
  }
  std::string path_;
};

TEST_F(BadCheckpoint, MissingFile) {
  fs::remove(path_);
  expect_refused("no such file");
}

TEST_F(BadCheckpoint, NotHdf5) {
  std::ofstream(path_, std::ios::trunc) << "this is not an HDF5 file\n";
  expect_refused("not an HDF5 file");
}

TEST_F(BadCheckpoint, Truncated) {
  fs::resize_file(path_, fs::file_size(path_) / 2);
  expect_refused("checkpoint");
}

TEST_F(BadCheckpoint, OtherVersion) {
  {
    swell::h5::Handle f = swell::h5::open_file_rw(path_);
    swell::h5::write_attribute_fixed(f.get(), "version", "0.0.9");
  }
  expect_refused("written by swell 0.0.9, this is swell");
}

TEST_F(BadCheckpoint, HdfButNotSwell) {
  { swell::h5::Handle f = swell::h5::create_file(path_); swell::h5::create_group(f.get(), "data"); }
  expect_refused("not a swell checkpoint");
}

TEST_F(BadCheckpoint, OutputFileIsNotACheckpoint) {
  {
    swell::RunOutput out(path_, config(), meta());
    swell::Simulation sim(config());
    out.append(sim.sample());
  }
  expect_refused("a swell output file, not a checkpoint");
}

TEST_F(BadCheckpoint, MissingDataset) {
  {
    swell::h5::Handle f = swell::h5::open_file_rw(path_);
    ASSERT_GE(H5Ldelete(f.get(), "history/roll_y", H5P_DEFAULT), 0);
  }
  expect_refused("dataset /history/roll_y is missing");
}

TEST_F(BadCheckpoint, WrongSize) {
  replace("particles", "radius", std::vector<double>(63, 1e-3));
  expect_refused("dataset /particles/radius has 63 rows, expected 64");
}

TEST_F(BadCheckpoint, NonFiniteValue) {
  std::vector<double> v(64, 0.0);
  v[7] = std::numeric_limits<double>::quiet_NaN();
  replace("particles", "vy", v);
  expect_refused("/particles/vy[7] = nan is not finite");
}

TEST_F(BadCheckpoint, IdsNotAPermutation) {
  std::vector<std::int64_t> id(64);
  for (std::size_t k = 0; k < id.size(); ++k) id[k] = static_cast<std::int64_t>(k);
  id[5] = 4;
  replace("particles", "id", id);
  expect_refused("/particles/id is not a permutation of 0..63");
}

TEST_F(BadCheckpoint, PairIndexOutOfRange) {
  auto first = swell::h5::read_dataset_int(swell::h5::open_file(path_).get(), "pair_list/first");
  ASSERT_FALSE(first.empty());
  first[0] = 64;
  replace("pair_list", "first", first);
  expect_refused("outside 0..63");
}

TEST_F(BadCheckpoint, KeysNotSorted) {
  std::vector<std::int64_t> first, second, key;
  {
    swell::h5::Handle f = swell::h5::open_file(path_);
    first = swell::h5::read_dataset_int(f.get(), "pair_list/first");
    second = swell::h5::read_dataset_int(f.get(), "pair_list/second");
    key = swell::h5::read_dataset_int(f.get(), "pair_list/key");
  }
  ASSERT_GE(key.size(), 2u);
  std::swap(first[0], first[1]), std::swap(second[0], second[1]), std::swap(key[0], key[1]);
  replace("pair_list", "first", first);
  replace("pair_list", "second", second);
  replace("pair_list", "key", key);
  expect_refused("/pair_list/key is not strictly increasing at 1");
}

TEST_F(BadCheckpoint, CorruptedDataBytesFailTheChecksum) {
  // A flipped byte in the middle of /particles/x: only the Fletcher-32 checksum can see it.
  haddr_t offset = 0;
  {
    swell::h5::Handle f = swell::h5::open_file(path_);
    swell::h5::Handle set(H5Dopen2(f.get(), "particles/x", H5P_DEFAULT), H5Dclose, "open x");
    hsize_t size = 0;
    haddr_t address = 0;
    unsigned filter_mask = 0;
    hsize_t chunk_offset[1] = {0};
    ASSERT_GE(H5Dget_chunk_info_by_coord(set.get(), chunk_offset, &filter_mask, &address, &size), 0);
    offset = address + 8 * 20 + 3;  // byte 3 of x[20]
  }
  std::fstream io(path_, std::ios::in | std::ios::out | std::ios::binary);
  io.seekg(static_cast<std::streamoff>(offset));
  const char c = static_cast<char>(io.get());
  io.seekp(static_cast<std::streamoff>(offset));
  io.put(static_cast<char>(c ^ 0x10));
  io.close();
  expect_refused("damaged or truncated");
}

TEST(CheckpointCorruption, EveryFlippedByteIsRefusedOrHarmless) {
  // A byte flipped anywhere in the file either makes the reader refuse it or leaves the state
  // it reads unchanged (unused bytes, padding): never a different state.
  const std::string path = fresh("flip.checkpoint.h5");
  swell::Simulation sim = advanced(0.5);
  swell::CheckpointRun info = run_info("out.h5");
  info.runner.samples = 2;
  info.runner.next_sample = sim.time() + 1.0;
  swell::write_checkpoint(path, sim, info);
  std::ifstream in(path, std::ios::binary);
  const std::string original(std::istreambuf_iterator<char>(in), {});
  const swell::SimulationState reference = swell::read_checkpoint(path).state;
  int refused = 0, flips = 0;
  for (std::size_t offset = 0; offset < original.size(); offset += 97, ++flips) {
    std::string bytes = original;
    bytes[offset] = static_cast<char>(bytes[offset] ^ 0x5a);
    std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
    try {
      const swell::Checkpoint c = swell::read_checkpoint(path);
      expect_same_state(reference, c.state);
      if (HasFailure()) FAIL() << "a flip at byte " << offset << " changed the state read";
    } catch (const swell::CheckpointError&) {
      ++refused;
    }
  }
  EXPECT_GT(refused, flips / 2) << "most bytes of a checkpoint are checked";
}

TEST(CheckpointDefaults, IntervalAndPath) {
  const swell::Config c = config();
  const double growth = std::log(0.65 / c.initial_volume_fraction()) / (3.0 * 20.0);
  EXPECT_DOUBLE_EQ(swell::default_checkpoint_interval(c), (growth + 0.02) / 20.0);
  EXPECT_EQ(swell::default_checkpoint_path("out/run.h5"), "out/run.checkpoint.h5");
  EXPECT_EQ(swell::default_checkpoint_path("run.hdf"), "run.hdf.checkpoint.h5");
}
