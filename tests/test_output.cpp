// The HDF5 file of a run: round trip through the HDF5 library, bitwise determinism, and a
// valid file after a numerical failure.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "swell/engine/config.hpp"
#include "swell/engine/hdf5_file.hpp"
#include "swell/engine/run_output.hpp"
#include "swell/engine/runner.hpp"
#include "swell/engine/simulation.hpp"
#include "swell/engine/state_file.hpp"

using namespace swell;
using ::testing::HasSubstr;

namespace {

// 27 spheres, the paper's lattice spacing, a short growth: a few thousand steps.
const std::vector<std::string> kTiny = {"system.n_per_side=3", "system.box_length=0.00625",
                                        "growth.target_volume_fraction=0.07", "output.interval=0.002"};

// The process id keeps concurrent test runs (other build directories, other worktrees on the
// same machine) from writing the same file: a shared name made StateFile tests fail at random.
std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          ("swell_test_" + name + "_" + std::to_string(getpid()) + ".h5"))
      .string();
}

struct Recorded {
  std::vector<Sample> samples;
  RunResult result;
};

Recorded run_to_file(const Config& config, const std::string& path) {
  Recorded r;
  Simulation sim(config);
  RunOutput out(path, config, RunMetadata{"# test\n", "test.toml", kTiny, "reference", 1});
  RunOptions options;
  options.on_sample = [&r](const Sample& s) { r.samples.push_back(s); };
  r.result = run(sim, &out, options);
  return r;
}

}  // namespace

TEST(RunOutput, SeriesRoundTripThroughHdf5) {
  const Config config = parse_config("", kTiny);
  const std::string path = temp_path("roundtrip");
  const Recorded rec = run_to_file(config, path);
  ASSERT_EQ(rec.result.status, "completed");
  ASSERT_GT(rec.samples.size(), 3u);

  h5::Handle file = h5::open_file(path);
  const hid_t f = file.get();
  EXPECT_EQ(h5::read_attribute_string(f, "creator"), "swell");
  EXPECT_EQ(h5::read_attribute_string(f, "version"), kVersion);
  EXPECT_EQ(h5::read_attribute_int(f, "seed"), 1);
  // The stored effective config parses back to the same parameters.
  const Config back = parse_config(h5::read_attribute_string(f, "config"), {});
  EXPECT_EQ(to_toml(back), to_toml(config));

  const std::size_t n = rec.samples.size();
  const auto time = h5::read_dataset_double(f, "series/time");
  const auto nu = h5::read_dataset_double(f, "series/volume_fraction");
  const auto p = h5::read_dataset_double(f, "series/pressure");
  const auto contacts = h5::read_dataset_int(f, "series/contacts");
  const auto stress = h5::read_dataset_double(f, "series/stress");
  ASSERT_EQ(time.size(), n);
  ASSERT_EQ(stress.size(), 9 * n);
  EXPECT_EQ(h5::dataset_shape(f, "series/stress"), (std::vector<hsize_t>{n, 3, 3}));
  for (std::size_t k = 0; k < n; ++k) {
    EXPECT_EQ(time[k], rec.samples[k].time);
    EXPECT_EQ(nu[k], rec.samples[k].volume_fraction);
    EXPECT_EQ(p[k], rec.samples[k].pressure);
    EXPECT_EQ(contacts[k], rec.samples[k].contacts);
    for (std::size_t a = 0; a < 9; ++a) EXPECT_EQ(stress[9 * k + a], rec.samples[k].stress[a]);
  }
  // Every series of the layout is there, with as many rows as samples and a unit.
  for (const auto& info : series_layout()) {
    ASSERT_TRUE(h5::exists(f, "series/" + info.name)) << info.name;
    EXPECT_EQ(h5::dataset_shape(f, "series/" + info.name)[0], n) << info.name;
  }
  // Parameters as attributes with units.
  h5::Handle normal = h5::open_group(f, "parameters/normal");
  EXPECT_EQ(h5::read_attribute_double(normal.get(), "k"), config.contact.normal.k2_hat);
  EXPECT_EQ(h5::read_attribute_double(normal.get(), "k1"), config.contact.normal.k1);
  EXPECT_EQ(h5::read_attribute_string(normal.get(), "k_unit"), "1e6 N/m");
  h5::Handle summary = h5::open_group(f, "summary");
  EXPECT_EQ(h5::read_attribute_string(summary.get(), "status"), "completed");
  EXPECT_EQ(h5::read_attribute_double(summary.get(), "volume_fraction"), rec.samples.back().volume_fraction);
  // Final state.
  const auto radius = h5::read_dataset_double(f, "final/particles/radius");
  const auto position = h5::read_dataset_double(f, "final/particles/position");
  ASSERT_EQ(radius.size(), 27u);
  ASSERT_EQ(position.size(), 81u);
  for (double x : position) {
    EXPECT_GE(x, 0.0);
    EXPECT_LT(x, config.system.box_length);
  }
  const auto pairs = h5::read_dataset_int(f, "final/contacts/pair");
  EXPECT_EQ(pairs.size(), 2u * static_cast<std::size_t>(rec.samples.back().contacts));
  std::filesystem::remove(path);
}

TEST(RunOutput, SameSeedGivesBitwiseIdenticalSeries) {
  const Config config = parse_config("", kTiny);
  const std::string a = temp_path("det_a"), b = temp_path("det_b");
  run_to_file(config, a);
  run_to_file(config, b);
  h5::Handle fa = h5::open_file(a), fb = h5::open_file(b);
  for (const auto& info : series_layout()) {
    const auto va = h5::read_dataset_double(fa.get(), "series/" + info.name);
    const auto vb = h5::read_dataset_double(fb.get(), "series/" + info.name);
    ASSERT_EQ(va.size(), vb.size()) << info.name;
    for (std::size_t k = 0; k < va.size(); ++k)
      ASSERT_EQ(std::memcmp(&va[k], &vb[k], sizeof(double)), 0) << info.name << " row " << k;
  }
  // A different seed changes the trajectory.
  const std::string c = temp_path("det_c");
  auto other = kTiny;
  other.push_back("disorder.seed=2");
  run_to_file(parse_config("", other), c);
  h5::Handle fc = h5::open_file(c);
  EXPECT_NE(h5::read_dataset_double(fa.get(), "series/kinetic_energy"),
            h5::read_dataset_double(fc.get(), "series/kinetic_energy"));
  for (const auto& p : {a, b, c}) std::filesystem::remove(p);
}

TEST(RunOutput, NumericalFailureLeavesAValidFileNamingStepAndParticles) {
  auto overrides = kTiny;
  overrides.push_back("safety.max_overlap=1e-9");  // the first real contact trips it
  overrides.push_back("growth.target_volume_fraction=0.3");
  const Config config = parse_config("", overrides);
  const std::string path = temp_path("failure");
  const Recorded rec = run_to_file(config, path);
  ASSERT_EQ(rec.result.status, "failed");
  EXPECT_THAT(rec.result.message, ::testing::MatchesRegex("step [0-9]+: overlap .* between particles [0-9]+ and [0-9]+ .*"));
  h5::Handle file = h5::open_file(path);
  h5::Handle summary = h5::open_group(file.get(), "summary");
  EXPECT_EQ(h5::read_attribute_string(summary.get(), "status"), "failed");
  EXPECT_THAT(h5::read_attribute_string(summary.get(), "message"), HasSubstr("safety.max_overlap"));
  EXPECT_EQ(h5::dataset_shape(file.get(), "series/time")[0], rec.samples.size());
  std::filesystem::remove(path);
}

TEST(Runner, SamplesEveryIntervalAndAtTheEnd) {
  const Config config = parse_config("", kTiny);
  Simulation sim(config);
  std::vector<Sample> samples;
  RunOptions options;
  options.on_sample = [&](const Sample& s) { samples.push_back(s); };
  run(sim, nullptr, options);
  ASSERT_GE(samples.size(), 3u);
  EXPECT_EQ(samples.front().time, 0.0);
  EXPECT_EQ(samples.back().phase, Phase::Done);
  // Round-off only: the volume sum over 27 cubes of radii and the cube root of the last factor.
  EXPECT_NEAR(samples.back().volume_fraction, 0.07, 1e-14 * 0.07);
  for (std::size_t k = 1; k + 1 < samples.size(); ++k) {
    // Each sample is the first step at or after a multiple of the interval.
    const double interval = config.output.interval;
    EXPECT_GE(samples[k].time, static_cast<double>(k) * interval * (1 - 1e-12));
    EXPECT_LT(samples[k].time - samples[k].dt, static_cast<double>(k) * interval);
  }
}

TEST(StateFile, FinalStateLoadsBackWithItsContactHistory) {
  const Config config = parse_config("", kTiny);
  const std::string path = temp_path("state");
  Simulation original(config);
  {
    RunOutput out(path, config, RunMetadata{"", "test.toml", kTiny, "simd", 1});
    run(original, &out);
  }
  Simulation loaded(config);
  load_final_state(loaded, path, Phase::Relaxation);
  const Particles& a = original.particles();
  const Particles& b = loaded.particles();
  ASSERT_EQ(a.size(), b.size());
  // Particle by particle, by id: the order in memory is each simulation's own.
  const std::vector<std::size_t> in_a = a.index_by_id(), in_b = b.index_by_id();
  for (std::size_t k = 0; k < a.size(); ++k) {
    const std::size_t u = in_a[k], v = in_b[k];
    EXPECT_EQ(a.x[u], b.x[v]);
    EXPECT_EQ(a.vz[u], b.vz[v]);
    EXPECT_EQ(a.wy[u], b.wy[v]);
    EXPECT_EQ(a.radius[u], b.radius[v]);
  }
  EXPECT_EQ(loaded.volume_fraction(), loaded.actual_volume_fraction());
  EXPECT_EQ(loaded.time(), original.time());
  // Every touching pair of the original has its history in the loaded simulation.
  std::size_t touching = 0;
  for (std::size_t q = 0; q < original.pairs().size(); ++q) {
    if (!(original.pair_results().flags[q] & kernels::kTouching)) continue;
    ++touching;
    const auto& keys = loaded.pairs().keys();
    const std::size_t r = loaded.pairs().find(original.pairs().keys()[q]);
    ASSERT_TRUE(r < keys.size() && keys[r] == original.pairs().keys()[q]);
    for (std::size_t f = 0; f < kernels::kBlockFields; ++f)
      EXPECT_EQ(loaded.history().at(f, r), original.history().at(f, q)) << "history field " << f;
  }
  EXPECT_GT(touching, 0u);
  EXPECT_EQ(loaded.sample().contacts, static_cast<std::int64_t>(touching));
  std::filesystem::remove(path);
}
