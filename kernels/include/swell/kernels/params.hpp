#pragma once
// Parameters of the contact law (model.md sections 1-3). Constant over a run; per-contact
// state lives in the history arrays. Units: code units (time 1 us, length 10 mm, mass 1 mg).

namespace swell::kernels {

struct NormalParams {
  double k2_hat = 100.0;  // maximal elastic stiffness k
  double k1 = 20.0;       // plastic loading stiffness
  double kc = 100.0;      // adhesion stiffness
  double phi_f = 0.05;    // plasticity range
  double gamma = 2e-4;    // normal viscosity gamma_n
};

// One of the three tangential modes (sliding, rolling, torsion): S1-S6.
struct TangentialParams {
  double k = 20.0;          // spring stiffness k_X
  double gamma = 5e-5;      // viscosity gamma_X
  double mu_static = 1.0;   // static Coulomb coefficient
  double mu_dynamic = 1.0;  // dynamic Coulomb coefficient
};

// delta*/d_ij of N1 and its inverse (N3), for the hysteretic law (k1 < k2_hat); the linear
// spring (k1 = k2_hat) uses neither, and they are left zero there.
struct PlasticityRange {
  double star = 0.0, inverse_star = 0.0, phi_f = 0.0;  // phi_f d_ij: N5's offset beyond delta*
  double slope = 0.0;  // (k2_hat - k1) / (delta*/d_ij): N3 as k2 2 a_i a_j = 2 k1 a_i a_j + slope delta_max (a_i + a_j)
  explicit PlasticityRange(const NormalParams& p) {
    if (p.k2_hat == p.k1) return;
    phi_f = p.phi_f;
    star = p.k2_hat / (p.k2_hat - p.k1) * p.phi_f;
    inverse_star = 1.0 / star;
    slope = (p.k2_hat - p.k1) * inverse_star;
  }
};

// Lever L in K3, K4, Q2, Q3.
enum class Lever { EffectiveDiameter, HalfEffectiveDiameter };
// Normal force that scales the Coulomb limits (S3).
enum class CoulombNormalForce { AdhesionCorrected, Absolute };

struct ContactParams {
  NormalParams normal;
  TangentialParams sliding;                           // mu = 1
  TangentialParams rolling{20.0, 5e-5, 0.1, 0.1};     // mu_r = 0.1
  TangentialParams torsion{20.0, 5e-5, 0.1, 0.1};     // mu_o = mu_r
  Lever lever = Lever::EffectiveDiameter;
  CoulombNormalForce coulomb = CoulombNormalForce::AdhesionCorrected;
};

// The parameters as the law multiplies by them, with their quotients, negations and
// differences. A loop computes them once, not once per batch: a division costs as much as ten
// multiplications and shares the unit that the law's own divisions and square roots wait for,
// and a negation or difference made per batch is two more instructions in a kernel that pays
// for each one (docs/benchmarks.md, "Twenty-second session"). The same doubles, so the same
// results.
struct ModeConstants {
  double minus_k, gamma, mu_static, mu_dynamic, minus_inverse_k;  // -k_X, gamma_X, mu, mu, -1/k_X (S4-S6)
  explicit ModeConstants(const TangentialParams& p)
      : minus_k(-p.k), gamma(p.gamma), mu_static(p.mu_static), mu_dynamic(p.mu_dynamic), minus_inverse_k(-1.0 / p.k) {}
};

struct NormalConstants {
  bool linear;  // k1 = k2_hat: N1's plain spring
  double k1, two_k1, k2_hat, k2_hat_minus_k1, kc, minus_kc, gamma;
  explicit NormalConstants(const NormalParams& p)
      : linear(p.k1 == p.k2_hat), k1(p.k1), two_k1(2.0 * p.k1), k2_hat(p.k2_hat), k2_hat_minus_k1(p.k2_hat - p.k1),
        kc(p.kc), minus_kc(-p.kc), gamma(p.gamma) {}
};

struct LawConstants {
  PlasticityRange range;
  NormalConstants normal;
  ModeConstants sliding, rolling, torsion;
  explicit LawConstants(const ContactParams& p)
      : range(p.normal), normal(p.normal), sliding(p.sliding), rolling(p.rolling), torsion(p.torsion) {}
};

// Bits of a contact's status word (per pair, written by every kernel).
enum ContactFlag : unsigned char {
  kTouching = 1,        // delta > 0
  kSliding = 2,         // sliding spring at the dynamic Coulomb limit (S6)
  kRollingLimit = 4,    // rolling spring at the limit
  kTorsionLimit = 8,    // torsion spring at the limit
  kAdhesive = 16,       // f_n < 0
  // Apart, with the pair's results and history stored as zero (N8). Every contact loop marks
  // the pairs it finds apart so; a later pass over a batch of such pairs that are still apart
  // then writes only their overlaps. Whoever writes history or results outside a contact loop
  // clears the mark (Simulation::forget_zeroed_pairs).
  kApartZeroed = 32,
};

}  // namespace swell::kernels
