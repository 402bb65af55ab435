#pragma once
// Contact duration (D1) and the explicit-integration stability limit for equal spheres.
#include "swell/engine/config.hpp"

namespace swell {

// Mass of a sphere of radius a (model.md section 0).
double sphere_mass(double density, double radius);
// t_c of D1 for the stiffness k2_hat and the reduced mass of two spheres of radius a.
double contact_duration(const Config& config, double radius);
// 2 / omega_max for two spheres of radius a: omega_max over the normal springs (k2_hat, kc)
// and the tangential modes with their effective masses (sliding 3.5 k_t/m_ij, rolling and
// torsion 2.5 k L^2/a^2 / m_ij). Velocity Verlet is unstable above it.
double stability_limit(const Config& config, double radius);

}  // namespace swell
