// End to end (label `long`): N = 216 grown from nu0 = 0.0579 to nu = 0.7 with the paper's
// parameters. Past jamming the pressure must rise with nu.
#include <gtest/gtest.h>

#include <vector>

#include "swell/engine/config.hpp"
#include "swell/engine/runner.hpp"
#include "swell/engine/simulation.hpp"

using namespace swell;

TEST(SwellingRun, PressureRisesMonotonicallyPastJamming) {
  const Config config = parse_config("", {"system.n_per_side=6", "system.box_length=0.0125",
                                          "growth.target_volume_fraction=0.7", "sliding.mu=0.01"});
  Simulation sim(config);
  std::vector<Sample> samples;
  RunOptions options;
  options.on_sample = [&](const Sample& s) { samples.push_back(s); };
  const RunResult result = run(sim, nullptr, options);
  ASSERT_EQ(result.status, "completed") << result.message;
  EXPECT_NEAR(samples.back().volume_fraction, 0.7, 1e-13);  // round-off of the volume sum

  // Jamming: the first sample with a mechanically stable network (Z >= 4).
  double nu_jam = 0;
  for (const auto& s : samples)
    if (s.coordination >= 4.0) {
      nu_jam = s.volume_fraction;
      break;
    }
  ASSERT_GT(nu_jam, 0.45) << "jammed implausibly early";
  ASSERT_LT(nu_jam, 0.66) << "never jammed";
  // Mean pressure in bins of width 0.01 in nu (the noise of single samples is averaged out),
  // from 0.02 above jamming: every bin higher than the one before.
  const double width = 0.01;
  std::vector<double> sum, count;
  const double start = nu_jam + 0.02;
  for (const auto& s : samples) {
    if (s.volume_fraction < start) continue;
    const auto bin = static_cast<std::size_t>((s.volume_fraction - start) / width);
    if (bin >= sum.size()) sum.resize(bin + 1, 0.0), count.resize(bin + 1, 0.0);
    sum[bin] += s.pressure;
    count[bin] += 1.0;
  }
  ASSERT_GE(sum.size(), 3u);
  for (std::size_t b = 1; b < sum.size(); ++b) {
    if (count[b] == 0 || count[b - 1] == 0) continue;
    EXPECT_GT(sum[b] / count[b], sum[b - 1] / count[b - 1])
        << "pressure fell between nu = " << start + static_cast<double>(b - 1) * width << " and " << start + static_cast<double>(b) * width;
  }
  // The dense end is a jammed, frictional packing (model.md section 6: Z ~ 6-8.5).
  EXPECT_GT(samples.back().coordination, 6.0);
  EXPECT_LT(samples.back().coordination, 9.0);
  EXPECT_GT(samples.back().pressure, 0.0);
}
