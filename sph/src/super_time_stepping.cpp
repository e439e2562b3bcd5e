// Split physical viscosity ([viscosity] integrator = "rkl2"): the viscous
// terms of Eq. 20 and their heating are taken out of the hydro step and
// integrated as their own operator P, by the second-order Runge-Kutta-Legendre
// super-time-stepping scheme RKL2 (Meyer, Balsara & Aslam 2014, MNRAS 438,
// 2748, Sect. 2.2). The hydro step H then has no viscous limit C_v h^2 / nu,
// and one step is Strang's P(dt/2) H(dt) P(dt/2), second order overall
// (docs/physics.md). P changes velocities and thermal energies only: the
// positions, densities, sound speeds and h of the last force time are held,
// so nu of the alpha law (alpha_ss c_s H, with c_s and r_xy frozen) is fixed
// during P and P is the linear parabolic operator the RKL2 stability bound is
// derived for. With block steps P acts on all particles at the big step's
// synchronisation points (step_block): the stress couples every particle to
// its neighbours, and an inactive particle's velocity is a prediction.
#include <algorithm>
#include <cmath>
#include <limits>

#include "sphdisc/simulation.hpp"

namespace sphdisc {

int rkl2_stages(double ratio) {
  // Stability of the s-stage RKL2 (MBA14 Eq. 17): dt_par >= dt / ((s^2 + s - 2) / 4),
  // dt_par the explicit (forward Euler) step; s >= 2 (s = 1 has no w_1).
  if (!(ratio > 1)) return 2;
  return std::max(2, static_cast<int>(std::ceil(0.5 * (std::sqrt(9.0 + 16.0 * ratio) - 1.0) - 1e-12)));
}

void Simulation::viscous_substep(double tau) {
  auto& p = p_;
  const std::size_t n = p.size();
  if (!hydro_.config().viscous_split || n == 0 || !(tau > 0)) return;
  if (!hydro_.adaptive_h()) grid_.build(p, hydro_.support_radius(), domain_);
  const ViscousState& vs = hydro_.viscous();
  // Spread over processes (every one holding every particle): each stage's two
  // passes cut over them, their results sent to all. Densities and h are held
  // through P, so one cut serves every stage.
  HydroShare cut;
  if (share_) cut = share_of(nullptr);
  const HydroShare* share = share_ ? &cut : nullptr;
  // Positions are held through P: every stage's passes read one set of lists.
  hydro_.record_viscous_lists(p, grid_, share);
  // Y_0 and M(Y_0): the stress, viscous accelerations and heating at the start.
  hydro_.compute_viscous(p, grid_, share);
  // The explicit step of the stiffest particle, C_v h^2 / nu, sets the stages.
  double dt_par = std::numeric_limits<double>::max();
#pragma omp parallel for reduction(min : dt_par) schedule(static)
  for (std::size_t i = 0; i < n; ++i)
    if (vs.nu[i] > 0)
      dt_par = std::min(dt_par, scene_.viscous_factor * p.smoothing_length[i] * p.smoothing_length[i] / vs.nu[i]);
  const int s = rkl2_stages(tau / dt_par);
  viscous_stages_ += static_cast<std::uint64_t>(s);
  particle_updates_ += static_cast<std::uint64_t>(s) * n;

  // MBA14 Eqs. 16: b_j = (j^2 + j - 2) / (2 j (j + 1)) for j >= 2, b_0 = b_1 = b_2 = 1/3,
  // a_j = 1 - b_j, w_1 = 4 / (s^2 + s - 2).
  auto b = [](int j) { return j < 2 ? 1.0 / 3.0 : (j * j + j - 2.0) / (2.0 * j * (j + 1.0)); };
  const double w1 = 4.0 / (s * s + s - 2.0);
  const std::vector<double> y0x = p.vx, y0y = p.vy, y0z = p.vz, y0u = p.internal_energy;
  const std::vector<double> m0x = vs.ax, m0y = vs.ay, m0z = vs.az;
  std::vector<double> y2x = y0x, y2y = y0y, y2z = y0z;  // Y_{j-2}, Y_0 for j = 2
  // The effective velocity Z_j with Y_j = Y_0 + tau M(Z_j) (M is linear: nu frozen): Z_0 = 0,
  // Z_1 = mu~_1 Y_0, Z_j = mu_j Z_{j-1} + nu_j Z_{j-2} + mu~_j Y_{j-1} + gamma~_j Y_0. The heating
  // is not run through the recursion: it is quadratic in v, and for modes stiff on tau
  // (lam tau > 2) the recursion turns it into cooling of up to ~lam tau times the true heating
  // (scripts/rkl2_heating.py). It is evaluated once at the end instead, below.
  std::vector<double> z1x(n), z1y(n), z1z(n), z2x(n, 0.0), z2y(n, 0.0), z2z(n, 0.0);
  // Y_1 = Y_0 + mu~_1 tau M(Y_0), mu~_1 = b_1 w_1.
  {
    const double m1 = b(1) * w1, mt = m1 * tau;
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < n; ++i) {
      p.vx[i] += mt * m0x[i];
      p.vy[i] += mt * m0y[i];
      p.vz[i] += mt * m0z[i];
      z1x[i] = m1 * y0x[i];
      z1y[i] = m1 * y0y[i];
      z1z[i] = m1 * y0z[i];
    }
  }
  // Y_j = mu_j Y_{j-1} + nu_j Y_{j-2} + (1 - mu_j - nu_j) Y_0 + mu~_j tau M(Y_{j-1})
  //       + gamma~_j tau M(Y_0), with mu_j = (2j - 1) b_j / (j b_{j-1}),
  // nu_j = -(j - 1) b_j / (j b_{j-2}), mu~_j = mu_j w_1, gamma~_j = -a_{j-1} mu~_j.
  for (int j = 2; j <= s; ++j) {
    hydro_.compute_viscous(p, grid_, share);
    const double mu = (2.0 * j - 1.0) / j * b(j) / b(j - 1);
    const double nu = -(j - 1.0) / j * b(j) / b(j - 2);
    const double c0 = 1.0 - mu - nu;
    const double mw = mu * w1, gw = -(1.0 - b(j - 1)) * mu * w1;
    const double mt = mw * tau, gt = gw * tau;
    auto stage = [&](double& y1, double& y2, double y0, double m1, double m0, double& z1, double& z2) {
      const double y = mu * y1 + nu * y2 + c0 * y0 + mt * m1 + gt * m0;
      const double z = mu * z1 + nu * z2 + mw * y1 + gw * y0;
      y2 = y1;
      y1 = y;
      z2 = z1;
      z1 = z;
    };
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < n; ++i) {
      stage(p.vx[i], y2x[i], y0x[i], vs.ax[i], m0x[i], z1x[i], z2x[i]);
      stage(p.vy[i], y2y[i], y0y[i], vs.ay[i], m0y[i], z1y[i], z2y[i]);
      stage(p.vz[i], y2z[i], y0z[i], vs.az[i], m0z[i], z1z[i], z2z[i]);
    }
  }
  // The heating over the super-step in the pair form of Eq. 22, du_i = -sum_j m_j v_ij .
  // (t_i / rho_i^2) . grad_i W_ij, with the stress t of Z_s (the one whose divergence moved the
  // velocities, Y_s - Y_0 = tau M(Z_s)) and the pair velocities of the mean (Y_0 + Y_s) / 2:
  // summed over the particles it is exactly the kinetic energy the super-step removed,
  // -sum m v_mean . (Y_s - Y_0), as in the explicit scheme pair by pair, and second order in
  // tau for smooth flows (Z_s and the mean are the mid-step velocity to O(tau^2)).
  {
    const std::vector<double> ysx = p.vx, ysy = p.vy, ysz = p.vz;
    p.vx = z1x;
    p.vy = z1y;
    p.vz = z1z;
    hydro_.compute_viscous_stress(p, grid_, share);
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < n; ++i) {
      p.vx[i] = 0.5 * (y0x[i] + ysx[i]);
      p.vy[i] = 0.5 * (y0y[i] + ysy[i]);
      p.vz[i] = 0.5 * (y0z[i] + ysz[i]);
    }
    hydro_.compute_viscous_rates(p, grid_, share);
    p.vx = ysx;
    p.vy = ysy;
    p.vz = ysz;
    // Z_s is a velocity (its stage weights sum to 1), so vs.du is a rate: the heat is tau times it.
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < n; ++i) p.internal_energy[i] = y0u[i] + tau * vs.du[i];
  }
  hydro_.forget_viscous_lists(p);
  // The floor of the hydro's energy update (Simulation::step), counted with it.
  std::uint64_t floored = 0;
#pragma omp parallel for reduction(+ : floored) schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    const double floor = 1e-3 * y0u[i];
    floored += p.internal_energy[i] < floor;
    p.internal_energy[i] = std::max(p.internal_energy[i], floor);
  }
  clamps_.energy_floor += floored;
}

}  // namespace sphdisc
