#pragma once
// Internal to the hydro passes: the terms a force pass sums over a neighbour
// pair, which of them a pass is instantiated with (TermSet), and the
// per-particle stores. Each pair term comes in the form of the smoothing
// policy's pair (hydro_smoothing.hpp): one symmetric gradient at the
// paper's h, or the gradients at h_i and h_j with the grad-h factors.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <limits>

#include "hydro_smoothing.hpp"
#include "sphdisc/hydro.hpp"

namespace sphdisc::hydro_detail {

// The terms of the momentum and energy equations a force pass sums:
// the pressure (Eqs. 7-9), Monaghan's artificial viscosity (Eqs. 12-14) and
// the Flebbe et al. physical viscosity (Eq. 20). An absent term is not
// computed and its state not read. TermSet<false, false, true> is the
// parabolic part alone (a super-time-stepping stage). With Dissipation the
// pass also sums and stores each particle's dissipation rate (p.heating).
template <bool Pressure, bool ArtificialViscosity, bool PhysicalViscosity, bool Dissipation = false>
struct TermSet {
  static constexpr bool kPressure = Pressure;
  static constexpr bool kArtificialViscosity = ArtificialViscosity;
  static constexpr bool kPhysicalViscosity = PhysicalViscosity;
  static constexpr bool kDissipation = Dissipation;
  static_assert(Pressure || !Dissipation, "the dissipation rate is stored with the forces");
  // Eq. 14 applies the viscosity as a factor (1 + eta_ij) of the pressure term.
  static_assert(Pressure || !ArtificialViscosity, "the artificial viscosity of Eq. 14 scales the pressure term");
  static_assert(Pressure || PhysicalViscosity, "a force pass with no term");
};

// The time-step limiter's gather, one neighbour j of an active particle i at a
// time (Saitoh & Makino 2009): the shortest step among i's neighbours (a step
// of 0 ticks is a particle injected this substep, not yet on a step), and, into
// j, the Courant step C h_j / v_sig,ij of the pair (v_sig symmetric in i and j,
// so it is the step j would choose itself were it active). The push is an
// atomic minimum: order-independent, hence the same with any thread count.
// Only a step that wakes j is pushed (its step longer than the limiter's ratio
// times it, the wake-up's own test, HydroConfig::limiter_tick): the minimum of
// the pushes then wakes j exactly when the minimum of all would, and the pairs
// that cannot wake j (nearly all) leave j's dt_signal unread.
// `seen`: whether i had any neighbour at all, so that a particle alone (no
// neighbour within its support) is told from one whose neighbours were all
// just injected (tick_neighbour 0 against the largest value).
struct LimiterGather {
  double tick = HUGE_VAL, ratio = 4;  // HydroConfig::limiter_tick, limiter_ratio
  std::uint64_t shortest = std::numeric_limits<std::uint64_t>::max();
  bool seen = false;
  void visit(Particles& p, std::size_t j, double courant_h_j, double v_sig) {
    visit_dt(p, j, courant_h_j / v_sig);
  }
  // The same with dt = C h_j / v_sig already evaluated.
  void visit_dt(Particles& p, std::size_t j, double dt) {
    const std::uint64_t len = p.tick_length[j];
    seen = true;
    if (len > 0) shortest = std::min(shortest, len);
    if (wakes(static_cast<double>(len), dt)) push(p, j, dt);
  }
  // What the force pass stores in tick_neighbour: 0 for no neighbour.
  std::uint64_t stored() const { return seen ? shortest : 0; }
  // Whether a pair step dt wakes a neighbour on a step of `len` ticks.
  bool wakes(double len, double dt) const { return len * tick > ratio * dt; }
  static void push(Particles& p, std::size_t j, double dt) {
    std::atomic_ref<double> target(p.dt_signal[j]);
    double cur = target.load(std::memory_order_relaxed);
    while (dt < cur && !target.compare_exchange_weak(cur, dt, std::memory_order_relaxed)) {
    }
  }
};

// ---- The velocity gradient and stress (Eqs. 16-19) -------------------------

// One neighbour's term of Eq. 18, V_ab += (v_j - v_i)_a f r_ij,b, where
// f r_ij = m_j / rho_j grad_i W_ij.
inline void add_velocity_gradient(double (&V)[3][3], const Particles& p, std::size_t i, std::size_t j, double f,
                                  double dx, double dy, double dz) {
  const double g[3] = {f * dx, f * dy, f * dz};
  const double dv[3] = {p.vx[j] - p.vx[i], p.vy[j] - p.vy[i], p.vz[j] - p.vz[i]};
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) V[a][b] += dv[a] * g[b];
}

// From the velocity gradient V_ab of particle i: the kinematic viscosity of
// the scene's law, the shear of Eq. 19 and the stress of Eq. 16, stored
// divided by rho_i^2 as Eq. 20 uses it.
inline void store_stress(const Particles& p, ViscousState& vs, const HydroConfig& c, std::size_t i,
                         const double (&V)[3][3]) {
  const double trace_factor = 2.0 / c.dimensions;  // 2/3 in 3D (Eq. 17)
  const double div = V[0][0] + V[1][1] + V[2][2];
  double nu = c.nu;
  if (c.viscosity_law == ViscosityLaw::kShakuraSunyaev) {
    const double rxy = std::hypot(p.x[i], p.y[i]);
    nu = shakura_sunyaev_nu(c.alpha_ss, p.sound_speed[i], rxy, c.central_mass);
  }
  const double eta_v = p.density[i] * nu;
  const double inv_rho2 = 1.0 / (p.density[i] * p.density[i]);
  auto sigma = [&](int a, int b) { return V[a][b] + V[b][a] - (a == b ? trace_factor * div : 0.0); };
  const double bulk = c.zeta_v * div;  // Eq. 16 second term (zeta_v = 0 by default)
  vs.sxx[i] = (eta_v * sigma(0, 0) + bulk) * inv_rho2;
  vs.syy[i] = (eta_v * sigma(1, 1) + bulk) * inv_rho2;
  vs.szz[i] = (eta_v * sigma(2, 2) + bulk) * inv_rho2;
  vs.sxy[i] = eta_v * sigma(0, 1) * inv_rho2;
  vs.sxz[i] = eta_v * sigma(0, 2) * inv_rho2;
  vs.syz[i] = eta_v * sigma(1, 2) * inv_rho2;
  vs.nu[i] = nu;
}

// ---- The force terms of one pair -------------------------------------------

// Particle i's share of the pressure terms.
struct PressureOf {
  double rho, p;
  double Pi;  // p_i / rho_i^2
  double A;   // p_i / (Omega_i rho_i^2), the grad-h pressure factor (= Pi with fixed h)
};

// The pair's separation r_ij = r_i - r_j, velocity v_ij = v_i - v_j and m_j.
struct PairKinematics {
  double dx, dy, dz, vx, vy, vz, m_j;
  double v_dot_r() const { return vx * dx + vy * dy + vz * dz; }
};

// The sums over i's neighbours.
struct ForceSums {
  double ax = 0, ay = 0, az = 0, du = 0;
  double heat = 0;  // the dissipative part of du (Particles::heating)
};

// What the pressure and viscosity terms of a pair read of neighbour j.
struct NeighbourOf {
  double rho, p, c;
  double omega;  // Omega_j (grad-h only)
};

// One pair's contributions to i's sums (each added to its sum in the list's
// order, so that a block of pairs evaluated at once sums as one pair at a time).
struct PairTerms {
  double ax = 0, ay = 0, az = 0, du = 0, heat = 0;
  void add_to(ForceSums& s) const {
    s.ax += ax;
    s.ay += ay;
    s.az += az;
    s.du += du;
    s.heat += heat;
  }
};

// Eqs. 12-14 of a pair: eta_ij for approaching pairs (v_ij.r_ij < 0), 0 for
// receding ones, and the pair's signal speed (the Courant limit's).
struct PairViscosity {
  double eta = 0;
  bool approaching = false;
  double v_sig;
};
template <class Pair>
inline PairViscosity artificial_viscosity(const Pair& g, const PairKinematics& k, double c_i, double c_j, double r2,
                                          double alpha, double beta) {
  // Evaluated for every pair and selected (no branch: a block of pairs at once).
  PairViscosity v;
  const double v_dot_r = k.v_dot_r();
  v.approaching = v_dot_r < 0;
  const double mu = pair::av_mu(g.h_ij(), v_dot_r, c_i, c_j, r2, g.xi_ij());
  const double eta = pair::av_eta(mu, alpha, beta);
  v.eta = v.approaching ? eta : 0.0;
  v.v_sig = v.approaching ? pair::signal_speed(c_i, c_j, eta, -v_dot_r / g.r) : std::max(c_i, c_j);
  return v;
}

// Eqs. 7 and 14 with one h: -m_j (p_i/rho_i^2 + p_j/rho_j^2)(1 + eta_ij) grad_i W_ij;
// and Eq. 9 for the gas pressure (the exact SPH form of -(p/rho) div v with
// summation density) plus half the symmetric artificial-viscosity term, so
// that sum m (eps + v^2/2) is conserved pair by pair.
inline PairTerms pressure_terms(const SymmetricPair& g, const PairKinematics& k, const PressureOf& i,
                                const NeighbourOf& j, double eta, bool approaching) {
  PairTerms t;
  const double gx = g.f * k.dx, gy = g.f * k.dy, gz = g.f * k.dz;  // grad_i W_ij
  const double P = pair::pressure_term(i.p, i.rho, j.p, j.rho, eta);
  t.ax = -(k.m_j * P * gx);
  t.ay = -(k.m_j * P * gy);
  t.az = -(k.m_j * P * gz);
  t.du = k.m_j * (i.Pi + 0.5 * (P - (i.Pi + j.p / (j.rho * j.rho)))) * (k.vx * gx + k.vy * gy + k.vz * gz);
  // The dissipation alone: the artificial-viscosity half of that term.
  t.heat = approaching ? 0.5 * k.m_j * eta * (i.Pi + j.p / (j.rho * j.rho)) * (k.vx * gx + k.vy * gy + k.vz * gz)
                       : 0.0;
  return t;
}

// The same with h_i and h_j and the grad-h terms (Price 2012 Eqs. 34-35 in the
// paper's notation):
//   dv_i/dt = -sum_j m_j [p_i/(Omega_i rho_i^2) grad W(h_i) + p_j/(Omega_j rho_j^2) grad W(h_j)
//                         + eta_ij (p_i/rho_i^2 + p_j/rho_j^2) mean(grad W)]
//   deps_i/dt = sum_j m_j [p_i/(Omega_i rho_i^2) v_ij.grad W(h_i) + eta_ij/2 (...) v_ij.mean(grad W)]
// the artificial viscosity (Eq. 14, eta_ij of Eq. 13 at h_ij) on the mean kernel
// gradient. Every pair term is antisymmetric, so momentum and total energy
// are conserved pair by pair as with fixed h.
inline PairTerms pressure_terms(const GradHPair& g, const PairKinematics& k, const PressureOf& i,
                                const NeighbourOf& j, double eta, bool approaching) {
  PairTerms t;
  const double A_j = j.p / (j.omega * j.rho * j.rho);
  const double f0 = i.A * g.fi + A_j * g.fj;
  const double e0 = i.A * g.fi;
  const double av = eta * (i.Pi + j.p / (j.rho * j.rho)) * 0.5 * (g.fi + g.fj);
  const double f = approaching ? f0 + av : f0;
  const double e = approaching ? e0 + 0.5 * av : e0;
  t.heat = approaching ? 0.5 * k.m_j * av * k.v_dot_r() : 0.0;
  t.ax = -(k.m_j * f * k.dx);
  t.ay = -(k.m_j * f * k.dy);
  t.az = -(k.m_j * f * k.dz);
  t.du = k.m_j * e * k.v_dot_r();
  return t;
}

// Eq. 20, m_j (t_i/rho_i^2 + t_j/rho_j^2) . grad_i W_ij, and the thermal-energy
// form of the viscous heating that makes the total energy of Eq. 22 conserved
// pair by pair: du_i/dt -= m_j v_ij . (t_i/rho_i^2) . grad_i W_ij. Si is i's
// stress over rho_i^2 (xx, yy, zz, xy, xz, yz).
inline void add_stress(const SymmetricPair& g, const PairKinematics& k, const double (&Si)[6],
                       const ViscousState& vs, std::size_t j, ForceSums& s) {
  const double gx = g.f * k.dx, gy = g.f * k.dy, gz = g.f * k.dz;
  const double Sj[6] = {vs.sxx[j], vs.syy[j], vs.szz[j], vs.sxy[j], vs.sxz[j], vs.syz[j]};
  const double T[6] = {Si[0] + Sj[0], Si[1] + Sj[1], Si[2] + Sj[2],
                       Si[3] + Sj[3], Si[4] + Sj[4], Si[5] + Sj[5]};
  s.ax += k.m_j * (T[0] * gx + T[3] * gy + T[4] * gz);
  s.ay += k.m_j * (T[3] * gx + T[1] * gy + T[5] * gz);
  s.az += k.m_j * (T[4] * gx + T[5] * gy + T[2] * gz);
  const double sgx = Si[0] * gx + Si[3] * gy + Si[4] * gz;
  const double sgy = Si[3] * gx + Si[1] * gy + Si[5] * gz;
  const double sgz = Si[4] * gx + Si[5] * gy + Si[2] * gz;
  const double heating = -k.m_j * (k.vx * sgx + k.vy * sgy + k.vz * sgz);
  s.du += heating;
  s.heat += heating;
}

// Eq. 20 with each stress on its own particle's kernel gradient.
inline void add_stress(const GradHPair& g, const PairKinematics& k, const double (&Si)[6],
                       const ViscousState& vs, std::size_t j, ForceSums& s) {
  const double gix = g.fi * k.dx, giy = g.fi * k.dy, giz = g.fi * k.dz;
  const double gjx = g.fj * k.dx, gjy = g.fj * k.dy, gjz = g.fj * k.dz;
  const double sgx = Si[0] * gix + Si[3] * giy + Si[4] * giz;
  const double sgy = Si[3] * gix + Si[1] * giy + Si[5] * giz;
  const double sgz = Si[4] * gix + Si[5] * giy + Si[2] * giz;
  s.ax += k.m_j * (sgx + vs.sxx[j] * gjx + vs.sxy[j] * gjy + vs.sxz[j] * gjz);
  s.ay += k.m_j * (sgy + vs.sxy[j] * gjx + vs.syy[j] * gjy + vs.syz[j] * gjz);
  s.az += k.m_j * (sgz + vs.sxz[j] * gjx + vs.syz[j] * gjy + vs.szz[j] * gjz);
  const double heating = -k.m_j * (k.vx * sgx + k.vy * sgy + k.vz * sgz);
  s.du += heating;
  s.heat += heating;
}

// A particle's summed accelerations and d eps/dt (and its dissipation rate),
// and its Courant limit C h / v_sig with, under physical viscosity, the
// viscous limit C_v h^2 / nu.
template <bool Viscous, bool Dissipation>
inline void store_forces(Particles& p, const ViscousState& vs, const HydroConfig& c, std::size_t i, double h,
                         const ForceSums& s, double vsig_max) {
  p.ax[i] = s.ax;
  p.ay[i] = s.ay;
  p.az[i] = s.az;
  p.du_dt[i] = s.du;
  if constexpr (Dissipation) p.heating[i] = s.heat;
  double dt = c.courant * h / vsig_max;
  if constexpr (Viscous)
    if (vs.nu[i] > 0) dt = std::min(dt, c.viscous_factor * h * h / vs.nu[i]);
  p.dt_limit[i] = dt;
}

// The physical-viscosity part alone (split viscosity): its accelerations and
// heating rate, into the viscous state; the hydro's fields are not touched.
inline void store_viscous_rates(ViscousState& vs, std::size_t i, const ForceSums& s) {
  vs.ax[i] = s.ax;
  vs.ay[i] = s.ay;
  vs.az[i] = s.az;
  vs.du[i] = s.du;
}

}  // namespace sphdisc::hydro_detail
