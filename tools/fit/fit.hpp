#pragma once
// Fits of the compression curve e(p) of a swelling run (model.md section 7):
//   two exponentials  e = c1 exp(-p/h1) + c2 exp(-p/h2)   (h1 <= h2 after sorting)
//   one exponential   e = c exp(-p/h)                      (for comparison)
// by Levenberg-Marquardt (Eigen), with automatic starting values and standard errors from the
// Jacobian at the optimum.
#include <stdexcept>
#include <string>
#include <vector>

namespace swell::fit {

class FitError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Curve {
  std::vector<double> pressure, void_ratio;
  double threshold = 0.0;       // pressures below were excluded (the gas stage)
  double final_pressure = 0.0;  // last growth-phase pressure
};

// Growth-phase samples (/series/phase == 1) of a run's HDF5 file with p above
// `relative_threshold` times the final growth pressure. Throws FitError naming the file.
Curve load_growth_curve(const std::string& path, double relative_threshold = 1e-3);

struct Parameter {
  double value = 0.0, error = 0.0;  // standard error
};

struct Result {
  std::vector<Parameter> parameters;  // two exponentials: c1, h1, c2, h2; one: c, h
  double rms = 0.0;                   // sqrt(mean squared residual)
  double r_squared = 0.0;
  std::size_t points = 0;
  double p_min = 0.0, p_max = 0.0;
  int iterations = 0;
};

// Throws FitError for too few points (fewer than 3 per parameter), non-finite data, or no
// convergence.
Result fit_two_exponentials(const std::vector<double>& p, const std::vector<double>& e);
Result fit_one_exponential(const std::vector<double>& p, const std::vector<double>& e);

}  // namespace swell::fit
