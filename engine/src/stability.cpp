#include "swell/engine/stability.hpp"

#include <algorithm>
#include <cmath>

namespace swell {

namespace {
constexpr double kPi = 3.14159265358979323846;
}

double sphere_mass(double density, double radius) {
  return density * 4.0 / 3.0 * kPi * radius * radius * radius;
}

double contact_duration(const Config& c, double radius) {
  const double m_ij = 0.5 * sphere_mass(c.system.density, radius);
  const double eta = c.contact.normal.gamma / (2.0 * m_ij);
  const double w0_sq = c.contact.normal.k2_hat / m_ij - eta * eta;  // D1
  // Overdamped pairs have no oscillation; fall back to the undamped period.
  const double w0 = w0_sq > 0.0 ? std::sqrt(w0_sq) : std::sqrt(c.contact.normal.k2_hat / m_ij);
  return kPi / w0;
}

double stability_limit(const Config& c, double radius) {
  const double m_ij = 0.5 * sphere_mass(c.system.density, radius);
  const double lever = c.contact.lever == kernels::Lever::EffectiveDiameter ? radius : 0.5 * radius;
  const double lever_sq = (lever / radius) * (lever / radius);
  const double k = std::max({c.contact.normal.k2_hat, c.contact.normal.kc, 3.5 * c.contact.sliding.k,
                             2.5 * lever_sq * c.contact.rolling.k, 2.5 * lever_sq * c.contact.torsion.k});
  return 2.0 / std::sqrt(k / m_ij);
}

}  // namespace swell
