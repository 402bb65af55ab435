#include "fit.hpp"

#include <fmt/format.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <unsupported/Eigen/LevenbergMarquardt>

#include "swell/engine/hdf5_file.hpp"

namespace swell::fit {
namespace {

using Vector = Eigen::VectorXd;
using Matrix = Eigen::MatrixXd;

// Sum of exponentials with parameters (c_k, log h_k): the log keeps the decay pressures
// positive and makes their scales, which span decades, comparable for the solver.
struct Exponentials : Eigen::DenseFunctor<double> {
  const Vector& p;
  const Vector& e;
  Exponentials(const Vector& p_, const Vector& e_, int terms)
      : Eigen::DenseFunctor<double>(2 * terms, static_cast<int>(p_.size())), p(p_), e(e_) {}
  int operator()(const Vector& x, Vector& r) const {
    r = -e;
    for (int k = 0; 2 * k < x.size(); ++k) r.array() += x[2 * k] * (-p.array() / std::exp(x[2 * k + 1])).exp();
    return 0;
  }
  int df(const Vector& x, Matrix& J) const {
    for (int k = 0; 2 * k < x.size(); ++k) {
      const double h = std::exp(x[2 * k + 1]);
      const Eigen::ArrayXd decay = (-p.array() / h).exp();
      J.col(2 * k) = decay.matrix();
      J.col(2 * k + 1) = (x[2 * k] * decay * p.array() / h).matrix();  // d/d(log h)
    }
    return 0;
  }
};

void check_data(const std::vector<double>& p, const std::vector<double>& e, std::size_t parameters) {
  if (p.size() != e.size()) throw FitError("fit: pressure and void ratio have different lengths");
  for (std::size_t k = 0; k < p.size(); ++k)
    if (!std::isfinite(p[k]) || !std::isfinite(e[k]))
      throw FitError(fmt::format("fit: non-finite data at point {} (p = {}, e = {})", k, p[k], e[k]));
  if (p.size() < 3 * parameters)
    throw FitError(fmt::format("fit: {} points are not enough for {} parameters (need at least {})", p.size(),
                               parameters, 3 * parameters));
}

// Best linear amplitudes for fixed decay pressures, and the residual sum of squares.
double amplitudes(const Vector& p, const Vector& e, const std::vector<double>& h, Vector& c) {
  Matrix A(p.size(), static_cast<Eigen::Index>(h.size()));
  for (std::size_t k = 0; k < h.size(); ++k) A.col(static_cast<Eigen::Index>(k)) = (-p.array() / h[k]).exp().matrix();
  c = A.colPivHouseholderQr().solve(e);
  return (A * c - e).squaredNorm();
}

Result solve(const std::vector<double>& pv, const std::vector<double>& ev, int terms) {
  check_data(pv, ev, static_cast<std::size_t>(2 * terms));
  const Vector p = Eigen::Map<const Vector>(pv.data(), static_cast<Eigen::Index>(pv.size()));
  const Vector e = Eigen::Map<const Vector>(ev.data(), static_cast<Eigen::Index>(ev.size()));
  const double p_min = std::max(p.minCoeff(), 1e-300), p_max = p.maxCoeff();
  if (!(p_max > p_min)) throw FitError("fit: all pressures are equal");
  // Starting values: decay pressures on a logarithmic grid from p_min/10 to 10 p_max, the
  // amplitudes by linear least squares for each choice, the best choice kept.
  std::vector<double> grid;
  for (double h = p_min / 10; h <= 10 * p_max; h *= 1.5) grid.push_back(h);
  double best = INFINITY;
  Vector x(2 * terms);
  Vector c;
  auto consider = [&](const std::vector<double>& h) {
    const double rss = amplitudes(p, e, h, c);
    if (rss < best && c.allFinite()) {
      best = rss;
      for (int k = 0; k < terms; ++k) x[2 * k] = c[k], x[2 * k + 1] = std::log(h[static_cast<std::size_t>(k)]);
    }
  };
  if (terms == 1) {
    for (double h : grid) consider({h});
  } else {
    for (std::size_t a = 0; a < grid.size(); ++a)
      for (std::size_t b = a + 2; b < grid.size(); ++b) consider({grid[a], grid[b]});
  }
  if (!std::isfinite(best)) throw FitError("fit: no starting values found");

  Exponentials f(p, e, terms);
  Eigen::LevenbergMarquardt<Exponentials> lm(f);
  lm.setMaxfev(2000);
  lm.setXtol(1e-12);
  lm.setFtol(1e-14);
  const auto status = lm.minimize(x);
  using namespace Eigen::LevenbergMarquardtSpace;
  if (status == ImproperInputParameters || status == TooManyFunctionEvaluation || !x.allFinite())
    throw FitError(fmt::format("fit: Levenberg-Marquardt did not converge (status {}, {} evaluations)",
                               static_cast<int>(status), lm.nfev()));

  Vector r(p.size());
  f(x, r);
  Matrix J(p.size(), 2 * terms);
  f.df(x, J);
  const double rss = r.squaredNorm();
  const auto n = static_cast<double>(p.size());
  const double dof = n - 2.0 * terms;
  // Covariance s^2 (J^T J)^-1; a singular J^T J (two equal decays) has no standard errors.
  const Matrix JtJ = J.transpose() * J;
  Eigen::FullPivLU<Matrix> lu(JtJ);
  if (!lu.isInvertible())
    throw FitError("fit: the parameters are not determined by the data (singular Jacobian; try one exponential)");
  const Matrix cov = (rss / dof) * lu.inverse();
  Result res;
  res.points = pv.size();
  res.p_min = p.minCoeff();
  res.p_max = p_max;
  res.iterations = static_cast<int>(lm.iterations());
  res.rms = std::sqrt(rss / n);
  res.r_squared = 1.0 - rss / (e.array() - e.mean()).square().sum();
  std::vector<int> order(static_cast<std::size_t>(terms));
  for (int k = 0; k < terms; ++k) order[static_cast<std::size_t>(k)] = k;
  std::sort(order.begin(), order.end(), [&](int a, int b) { return x[2 * a + 1] < x[2 * b + 1]; });
  for (int k : order) {
    const double h = std::exp(x[2 * k + 1]);
    res.parameters.push_back({x[2 * k], std::sqrt(std::max(0.0, cov(2 * k, 2 * k)))});
    res.parameters.push_back({h, h * std::sqrt(std::max(0.0, cov(2 * k + 1, 2 * k + 1)))});  // delta method
  }
  return res;
}

}  // namespace

Result fit_two_exponentials(const std::vector<double>& p, const std::vector<double>& e) { return solve(p, e, 2); }
Result fit_one_exponential(const std::vector<double>& p, const std::vector<double>& e) { return solve(p, e, 1); }

Curve load_growth_curve(const std::string& path, double relative_threshold) {
  std::vector<double> p, e;
  std::vector<std::int64_t> phase;
  try {
    h5::Handle file = h5::open_file(path);
    if (!h5::exists(file.get(), "series/pressure"))
      throw FitError(fmt::format("{}: not a swell output file (no /series/pressure)", path));
    p = h5::read_dataset_double(file.get(), "series/pressure");
    e = h5::read_dataset_double(file.get(), "series/void_ratio");
    phase = h5::read_dataset_int(file.get(), "series/phase");
  } catch (const h5::Hdf5Error& err) {
    throw FitError(fmt::format("{}: {}", path, err.what()));
  }
  Curve c;
  std::size_t last = p.size();
  for (std::size_t k = 0; k < phase.size(); ++k)
    if (phase[k] == 1) last = k;
  if (last == p.size()) throw FitError(fmt::format("{}: no growth-phase samples", path));
  c.final_pressure = p[last];
  c.threshold = relative_threshold * c.final_pressure;
  for (std::size_t k = 0; k <= last; ++k)
    if (phase[k] == 1 && p[k] > c.threshold) {
      c.pressure.push_back(p[k]);
      c.void_ratio.push_back(e[k]);
    }
  return c;
}

}  // namespace swell::fit
