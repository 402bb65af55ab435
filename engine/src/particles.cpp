#include "swell/engine/particles.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

namespace swell {
namespace {
constexpr double kPi = 3.14159265358979323846;

template <class V>
void apply(V& v, const std::vector<std::int32_t>& order) {
  V out(v.size());
  for (std::size_t k = 0; k < order.size(); ++k) out[k] = v[static_cast<std::size_t>(order[k])];
  v.swap(out);
}
}  // namespace

void Particles::resize(std::size_t n) {
  for (auto* a : {&x, &y, &z, &vx, &vy, &vz, &wx, &wy, &wz, &fx, &fy, &fz, &tx, &ty, &tz, &radius, &mass,
                  &inv_mass, &inv_inertia})
    a->assign(n, 0.0);
  id.assign(n, 0);
}

kernels::ParticleView Particles::view() const {
  return {x.data(), y.data(), z.data(), vx.data(), vy.data(), vz.data(),
          wx.data(), wy.data(), wz.data(), radius.data()};
}

void Particles::permute(const std::vector<std::int32_t>& order) {
  for (auto* a : {&x, &y, &z, &vx, &vy, &vz, &wx, &wy, &wz, &fx, &fy, &fz, &tx, &ty, &tz, &radius, &mass,
                  &inv_mass, &inv_inertia})
    apply(*a, order);
  apply(id, order);
}

void Particles::set_radius(std::size_t k, double r, double density) {
  radius[k] = r;
  mass[k] = density * 4.0 / 3.0 * kPi * r * r * r;
  inv_mass[k] = 1.0 / mass[k];
  inv_inertia[k] = inverse_inertia(mass[k], r);
}

std::vector<std::size_t> Particles::index_by_id() const {
  std::vector<std::size_t> index(size());
  for (std::size_t k = 0; k < size(); ++k) index[static_cast<std::size_t>(id[k])] = k;
  return index;
}

double Particles::smallest_radius() const {
  return size() ? *std::min_element(radius.begin(), radius.end()) : 0.0;
}

std::optional<Particles::BadParticle> Particles::first_bad_particle() const {
  const std::size_t n = size();
  std::vector<char> seen(n, 0);
  for (std::size_t k = 0; k < n; ++k) {
    const auto i = static_cast<std::size_t>(id[k]);
    if (id[k] < 0 || i >= n || seen[i]++) return BadParticle{k, "id", static_cast<double>(id[k])};
    const std::pair<const char*, double> values[] = {
        {"radius", radius[k]}, {"mass", mass[k]}, {"inv_mass", inv_mass[k]}, {"inv_inertia", inv_inertia[k]}};
    for (const auto& [name, v] : values)
      if (!(std::isfinite(v) && v > 0.0)) return BadParticle{k, name, v};
  }
  return std::nullopt;
}

void Particles::resync_inverses() { resync_inverses(0, size()); }

void Particles::resync_inverses(std::size_t begin, std::size_t end) {
  for (std::size_t k = begin; k < end; ++k) {
    inv_mass[k] = 1.0 / mass[k];
    inv_inertia[k] = inverse_inertia(mass[k], radius[k]);
  }
}

}  // namespace swell
