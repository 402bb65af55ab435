// swell-fit: recovery of known parameters, standard errors that mean what they say, and clear
// errors for bad data.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include "fit.hpp"
#include "swell/engine/config.hpp"
#include "swell/engine/run_output.hpp"
#include "swell/engine/runner.hpp"
#include "swell/engine/simulation.hpp"

using swell::fit::FitError;
using ::testing::HasSubstr;

namespace {

struct Synthetic {
  std::vector<double> p, e;
};

// Two exponentials on a logarithmic pressure axis (as a swelling run samples it), with Gaussian
// noise of the given size.
Synthetic synthetic(double c1, double h1, double c2, double h2, double noise, unsigned seed, int n = 300) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> gauss(0.0, noise);
  Synthetic s;
  for (int k = 0; k < n; ++k) {
    const double p = std::pow(10.0, -0.5 + 4.0 * k / (n - 1));  // 0.3 .. 3000
    s.p.push_back(p);
    s.e.push_back(c1 * std::exp(-p / h1) + c2 * std::exp(-p / h2) + (noise > 0 ? gauss(rng) : 0.0));
  }
  return s;
}

}  // namespace

TEST(TwoExponentialFit, RecoversExactParametersFromNoiseFreeData) {
  const Synthetic s = synthetic(0.25, 10.0, 0.6, 2000.0, 0.0, 1);
  const auto r = swell::fit::fit_two_exponentials(s.p, s.e);
  ASSERT_EQ(r.parameters.size(), 4u);
  EXPECT_NEAR(r.parameters[0].value, 0.25, 1e-6);
  EXPECT_NEAR(r.parameters[1].value, 10.0, 1e-5 * 10.0);
  EXPECT_NEAR(r.parameters[2].value, 0.6, 1e-6);
  EXPECT_NEAR(r.parameters[3].value, 2000.0, 1e-5 * 2000.0);
  EXPECT_LT(r.rms, 1e-8);
  EXPECT_GT(r.r_squared, 1.0 - 1e-12);
}

TEST(TwoExponentialFit, NoisyParametersLieWithinTheReportedStandardErrors) {
  // 20 noise realisations: each parameter should be within 3 of its standard errors of the truth
  // in almost every realisation (3 sigma: 99.7% for a well-determined fit); we allow one miss in
  // 20 per parameter, and also check that the errors are not inflated (most within 2 sigma).
  const double truth[4] = {0.25, 10.0, 0.6, 2000.0};
  const double sigma = 2e-3;
  int beyond3[4] = {0, 0, 0, 0}, within2[4] = {0, 0, 0, 0};
  for (unsigned seed = 1; seed <= 20; ++seed) {
    const Synthetic s = synthetic(truth[0], truth[1], truth[2], truth[3], sigma, seed);
    const auto r = swell::fit::fit_two_exponentials(s.p, s.e);
    EXPECT_NEAR(r.rms, sigma, 0.15 * sigma);  // the residuals are the noise
    for (int k = 0; k < 4; ++k) {
      const double z = std::abs(r.parameters[static_cast<std::size_t>(k)].value - truth[k]) /
                       r.parameters[static_cast<std::size_t>(k)].error;
      beyond3[k] += z > 3.0 ? 1 : 0;
      within2[k] += z <= 2.0 ? 1 : 0;
    }
  }
  for (int k = 0; k < 4; ++k) {
    EXPECT_LE(beyond3[k], 1) << "parameter " << k;
    EXPECT_GE(within2[k], 15) << "parameter " << k;
  }
}

TEST(OneExponentialFit, RecoversASingleDecay) {
  const Synthetic s = synthetic(0.8, 500.0, 0.0, 1.0, 0.0, 1);
  const auto r = swell::fit::fit_one_exponential(s.p, s.e);
  ASSERT_EQ(r.parameters.size(), 2u);
  EXPECT_NEAR(r.parameters[0].value, 0.8, 1e-8);
  EXPECT_NEAR(r.parameters[1].value, 500.0, 1e-6);
}

TEST(FitErrors, TooFewPointsNonFiniteAndMismatchedData) {
  const Synthetic s = synthetic(0.25, 10.0, 0.6, 2000.0, 0.0, 1, 11);
  EXPECT_THAT([&] { swell::fit::fit_two_exponentials(s.p, s.e); },
              ::testing::ThrowsMessage<FitError>(HasSubstr("11 points are not enough for 4 parameters")));
  Synthetic bad = synthetic(0.25, 10.0, 0.6, 2000.0, 0.0, 1);
  bad.e[7] = std::nan("");
  EXPECT_THAT([&] { swell::fit::fit_two_exponentials(bad.p, bad.e); },
              ::testing::ThrowsMessage<FitError>(HasSubstr("non-finite data at point 7")));
  bad = synthetic(0.25, 10.0, 0.6, 2000.0, 0.0, 1);
  bad.e.pop_back();
  EXPECT_THAT([&] { swell::fit::fit_one_exponential(bad.p, bad.e); },
              ::testing::ThrowsMessage<FitError>(HasSubstr("different lengths")));
  const std::vector<double> flat_p(20, 3.0), flat_e(20, 0.5);
  EXPECT_THAT([&] { swell::fit::fit_one_exponential(flat_p, flat_e); },
              ::testing::ThrowsMessage<FitError>(HasSubstr("all pressures are equal")));
}

TEST(GrowthCurve, LoadsGrowthSamplesAboveTheThresholdAndRejectsOtherFiles) {
  const auto path = (std::filesystem::temp_directory_path() / ("swell_fit_curve_" + std::to_string(getpid()) + ".h5")).string();
  const swell::Config config = swell::parse_config(
      "", {"system.n_per_side=3", "system.box_length=0.00625", "growth.target_volume_fraction=0.07",
           "output.interval=0.002"});
  {
    swell::Simulation sim(config);
    swell::RunOutput out(path, config, swell::RunMetadata{});
    swell::run(sim, &out);
  }
  const auto curve = swell::fit::load_growth_curve(path, 0.0);
  ASSERT_FALSE(curve.pressure.empty());
  for (double p : curve.pressure) EXPECT_GT(p, curve.threshold);
  EXPECT_EQ(curve.pressure.size(), curve.void_ratio.size());
  const auto strict = swell::fit::load_growth_curve(path, 0.5);
  EXPECT_LE(strict.pressure.size(), curve.pressure.size());
  EXPECT_EQ(strict.threshold, 0.5 * strict.final_pressure);
  std::filesystem::remove(path);

  const auto junk = (std::filesystem::temp_directory_path() / ("swell_fit_junk_" + std::to_string(getpid()) + ".h5")).string();
  std::ofstream(junk) << "not hdf5";
  EXPECT_THAT([&] { swell::fit::load_growth_curve(junk); },
              ::testing::ThrowsMessage<FitError>(HasSubstr(junk)));
  std::filesystem::remove(junk);
}
