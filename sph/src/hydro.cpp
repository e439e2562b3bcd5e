#include "sphdisc/hydro.hpp"

#include <algorithm>
#include <atomic>
#include <limits>

namespace sphdisc {

HydroConfig HydroConfig::from_scene(const Scene& s) {
  HydroConfig c;
  c.dimensions = s.dimensions;
  c.h = s.h;
  c.gamma = s.gamma;
  c.alpha = s.alpha;
  c.beta = s.beta;
  c.xi = s.xi * s.h * s.h;
  c.artificial_viscosity = s.artificial_viscosity && (s.alpha > 0 || s.beta > 0);
  // alpha_ss = 0 (or nu = 0) is the inviscid model: the viscous passes are not composed.
  c.physical_viscosity = s.physical_viscosity &&
                         (s.viscosity_law == ViscosityLaw::kConstant ? (s.nu > 0 || s.zeta_v > 0)
                                                                     : (s.alpha_ss > 0 || s.zeta_v > 0));
  c.viscosity_law = s.viscosity_law;
  c.alpha_ss = s.alpha_ss;
  c.nu = s.nu;
  c.zeta_v = s.zeta_v;
  c.central_mass = s.frame == Frame::kBinary ? 1.0 / (1.0 + s.q()) : 1.0;
  c.kernel = s.kernel;
  c.courant = s.courant;
  c.viscous_factor = s.viscous_factor;
  c.limiter = s.block_steps && s.step_limiter;
  c.adaptive_h = s.adaptive_h;
  c.xi_factor = s.xi;
  c.h_factor = smoothing_factor(s.target_neighbours, s.dimensions);
  c.h_min = s.h_min_h * s.h;
  c.h_max = s.h_max_h * s.h;
  c.h_tolerance = s.h_tolerance;
  c.domain = scene_domain(s);
  // The minimum image needs the support 2h below half of a periodic box.
  for (int k = 0; k < s.dimensions; ++k)
    if (s.periodic[k]) c.h_max = std::min(c.h_max, 0.2499 * (s.box_max[k] - s.box_min[k]));
  return c;
}

Domain scene_domain(const Scene& s) {
  Domain d;
  d.dimensions = s.dimensions;
  for (int k = 0; k < 3; ++k) {
    d.periodic[k] = s.periodic[k];
    d.box_min[k] = s.box_min[k];
    d.box_max[k] = s.box_max[k];
  }
  return d;
}

double smoothing_factor(double neighbours, int dim) {
  // N = V_d (2 eta)^d: the particles inside the support 2h at uniform density.
  const double unit_ball = dim == 1 ? 2.0 : dim == 2 ? M_PI : 4.0 * M_PI / 3.0;
  return 0.5 * std::pow(neighbours / unit_ball, 1.0 / dim);
}

void ViscousState::resize(std::size_t n) {
  for (auto* v : {&sxx, &syy, &szz, &sxy, &sxz, &syz, &nu}) v->assign(n, 0.0);
}


namespace {

// The time-step limiter's gather, one neighbour j of an active particle i at a
// time (Saitoh & Makino 2009): the shortest step among i's neighbours (a step
// of 0 ticks is a particle injected this substep, not yet on a step), and, into
// j, the Courant step C h_j / v_sig,ij of the pair (v_sig symmetric in i and j,
// so it is the step j would choose itself were it active). The push is an
// atomic minimum: order-independent, hence the same with any thread count.
struct LimiterGather {
  std::uint64_t shortest = std::numeric_limits<std::uint64_t>::max();
  void visit(Particles& p, std::size_t j, double courant_h_j, double v_sig) {
    if (p.tick_length[j] > 0) shortest = std::min(shortest, p.tick_length[j]);
    const double dt = courant_h_j / v_sig;
    std::atomic_ref<double> target(p.dt_signal[j]);
    double cur = target.load(std::memory_order_relaxed);
    while (dt < cur && !target.compare_exchange_weak(cur, dt, std::memory_order_relaxed)) {
    }
  }
};

// Eq. 11: rho_i = sum_j m_j W_ij (self term included); then Eq. 4.
template <class K>
void density_pass(Particles& p, const NeighbourGrid& grid, const Kernel<K>& W, double gamma,
                  const ActiveSet* active) {
  const std::size_t n = active ? active->size() : p.size();
  const double w0 = W.W(0.0);
#pragma omp parallel for schedule(dynamic, 256)
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t i = active ? (*active)[k] : k;
    double rho = p.mass[i] * w0;
    grid.for_each_neighbour(p, p.x[i], p.y[i], p.z[i], i,
                            [&](std::size_t j, double, double, double, double r2) {
                              rho += p.mass[j] * W.W(std::sqrt(r2));
                            });
    p.density[i] = rho;
    p.pressure[i] = (gamma - 1.0) * rho * p.internal_energy[i];
    p.sound_speed[i] = std::sqrt(gamma * p.pressure[i] / rho);
  }
}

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

// Eq. 18 in difference form, V_ab = sum_j m_j (v_j - v_i)_a / rho_j dW_ij/dx_b
// (exact zero for uniform flow, docs/conventions.md), then the shear of Eq. 19 and the
// stress of Eq. 16, stored divided by rho_i^2 as Eq. 20 uses it.
template <class K>
void gradient_pass(Particles& p, const NeighbourGrid& grid, const Kernel<K>& W, ViscousState& vs,
                   const HydroConfig& c, const ActiveSet* active) {
  vs.resize(p.size());
  const std::size_t n = active ? active->size() : p.size();
#pragma omp parallel for schedule(dynamic, 256)
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t i = active ? (*active)[k] : k;
    double V[3][3] = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
    grid.for_each_neighbour(p, p.x[i], p.y[i], p.z[i], i,
                            [&](std::size_t j, double dx, double dy, double dz, double r2) {
                              if (r2 <= 0) return;
                              const double r = std::sqrt(r2);
                              add_velocity_gradient(V, p, i, j, p.mass[j] / p.density[j] * W.dW_dr(r) / r, dx, dy, dz);
                            });
    store_stress(p, vs, c, i, V);
  }
}

// A particle's summed accelerations and d eps/dt, and its Courant limit
// C h / v_sig with, under physical viscosity, the viscous limit C_v h^2 / nu.
template <bool Viscous>
inline void store_forces(Particles& p, const ViscousState& vs, const HydroConfig& c, std::size_t i, double h,
                         double ax, double ay, double az, double du, double heat, double vsig_max) {
  p.ax[i] = ax;
  p.ay[i] = ay;
  p.az[i] = az;
  p.du_dt[i] = du;
  p.heating[i] = heat;
  double dt = c.courant * h / vsig_max;
  if constexpr (Viscous)
    if (vs.nu[i] > 0) dt = std::min(dt, c.viscous_factor * h * h / vs.nu[i]);
  p.dt_limit[i] = dt;
}

// Eqs. 7, 8, 12-14 and, with Viscous, Eq. 20 and the thermal-energy form of the
// viscous heating that makes the total energy of Eq. 22 conserved pair by pair:
//   du_i/dt += -sum_j m_j v_ij . (t_i / rho_i^2) . grad_i W_ij.
template <class K, bool AV, bool Viscous>
void force_pass(Particles& p, const NeighbourGrid& grid, const Kernel<K>& W, ViscousState& vs,
                const HydroConfig& c, const ActiveSet* active) {
  const std::size_t n = active ? active->size() : p.size();
  const double h = c.h;
#pragma omp parallel for schedule(dynamic, 256)
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t i = active ? (*active)[k] : k;
    const double rho_i = p.density[i], p_i = p.pressure[i], c_i = p.sound_speed[i];
    const double vxi = p.vx[i], vyi = p.vy[i], vzi = p.vz[i];
    double ax = 0, ay = 0, az = 0, du = 0, heat = 0, vsig_max = c_i;
    double Si[6] = {0, 0, 0, 0, 0, 0};
    if constexpr (Viscous) {
      Si[0] = vs.sxx[i]; Si[1] = vs.syy[i]; Si[2] = vs.szz[i];
      Si[3] = vs.sxy[i]; Si[4] = vs.sxz[i]; Si[5] = vs.syz[i];
    }
    LimiterGather lim;
    grid.for_each_neighbour(p, p.x[i], p.y[i], p.z[i], i,
                            [&](std::size_t j, double dx, double dy, double dz, double r2) {
      if (r2 <= 0) return;
      double v_sig = std::max(c_i, p.sound_speed[j]);
      const double r = std::sqrt(r2);
      const double f = W.dW_dr(r) / r;
      const double gx = f * dx, gy = f * dy, gz = f * dz;  // grad_i W_ij
      const double vx = vxi - p.vx[j], vy = vyi - p.vy[j], vz = vzi - p.vz[j];
      const double m_j = p.mass[j];
      double eta = 0.0;
      if constexpr (AV) {
        const double v_dot_r = vx * dx + vy * dy + vz * dz;
        if (v_dot_r < 0) {
          const double mu = pair::av_mu(h, v_dot_r, c_i, p.sound_speed[j], r2, c.xi);
          eta = pair::av_eta(mu, c.alpha, c.beta);
          v_sig = pair::signal_speed(c_i, p.sound_speed[j], eta, -v_dot_r / r);
          vsig_max = std::max(vsig_max, v_sig);
        }
      }
      if (c.limiter) lim.visit(p, j, c.courant * h, v_sig);
      const double Pi_term = p_i / (rho_i * rho_i);
      const double P = pair::pressure_term(p_i, rho_i, p.pressure[j], p.density[j], eta);
      ax -= m_j * P * gx;
      ay -= m_j * P * gy;
      az -= m_j * P * gz;
      // Eq. 9 for the gas pressure (the exact SPH form of -(p/rho) div v with
      // summation density), plus half the symmetric artificial-viscosity term,
      // so that sum m (eps + v^2/2) is conserved pair by pair.
      du += m_j * (Pi_term + 0.5 * (P - (Pi_term + p.pressure[j] / (p.density[j] * p.density[j])))) *
            (vx * gx + vy * gy + vz * gz);
      // The dissipation alone (the heating rate snapshots carry): the artificial-viscosity half.
      if constexpr (AV)
        if (eta > 0)
          heat += 0.5 * m_j * eta * (Pi_term + p.pressure[j] / (p.density[j] * p.density[j])) *
                  (vx * gx + vy * gy + vz * gz);
      if constexpr (Viscous) {
        const double Sj[6] = {vs.sxx[j], vs.syy[j], vs.szz[j], vs.sxy[j], vs.sxz[j], vs.syz[j]};
        const double T[6] = {Si[0] + Sj[0], Si[1] + Sj[1], Si[2] + Sj[2],
                             Si[3] + Sj[3], Si[4] + Sj[4], Si[5] + Sj[5]};
        // Eq. 20: (t_i/rho_i^2 + t_j/rho_j^2) . grad_i W_ij
        ax += m_j * (T[0] * gx + T[3] * gy + T[4] * gz);
        ay += m_j * (T[3] * gx + T[1] * gy + T[5] * gz);
        az += m_j * (T[4] * gx + T[5] * gy + T[2] * gz);
        const double sgx = Si[0] * gx + Si[3] * gy + Si[4] * gz;
        const double sgy = Si[3] * gx + Si[1] * gy + Si[5] * gz;
        const double sgz = Si[4] * gx + Si[5] * gy + Si[2] * gz;
        const double q_visc = -m_j * (vx * sgx + vy * sgy + vz * sgz);
        du += q_visc;
        heat += q_visc;
      }
    });
    if (c.limiter) p.tick_neighbour[i] = lim.shortest;
    store_forces<Viscous>(p, vs, c, i, h, ax, ay, az, du, heat, vsig_max);
  }
}

// ---- Variable smoothing length (adaptive h) --------------------------------
// W(r, h) = sigma_d / h^d w(r/h); its r and h derivatives for a per-particle h.
// Per-thread scratch list of (r, m_j) for the h iteration.
std::vector<std::pair<double, double>>& candidates_scratch() {
  thread_local std::vector<std::pair<double, double>> v;
  return v;
}

template <class K>
struct KernelOfH {
  int dim;
  double sigma;
  explicit KernelOfH(int d) : dim(d), sigma(K::sigma(d)) {}
  double inv_pow(double inv_h) const {  // h^-d, d <= 3
    return dim == 1 ? inv_h : dim == 2 ? inv_h * inv_h : inv_h * inv_h * inv_h;
  }
  // dW/dr / r (the factor of r_ij in grad W), zero outside the support.
  double grad_over_r(double r, double inv_h) const {
    const double q = r * inv_h;
    if (q >= K::kSupport || r <= 0) return 0.0;
    return sigma * inv_pow(inv_h) * inv_h * K::dw_dq(q) / r;
  }
};

// rho_i and h_i together (the "grad-h" SPH of Springel & Hernquist 2002; Price
// 2012 Sect. 2.3): h_i = eta (m_i / rho_i)^(1/d) with rho_i = sum_j m_j W(r_ij, h_i)
// (Eq. 11 at h_i), by Newton-Raphson on f(h) = rho(h) - m_i (eta/h)^d kept
// inside a bisection bracket, and Omega_i = 1 - (dh/drho) sum_j m_j dW_ij/dh.
// A particle whose root lies beyond [h_min, h_max] keeps the bound (Omega = 1).
template <class K>
void adaptive_density_pass(Particles& p, const LevelGrid& levels, const HydroConfig& c,
                           const ActiveSet* active, HydroFloors& floors) {
  const KernelOfH<K> W(c.dimensions);
  const int d = c.dimensions;
  const double eta_d = std::pow(c.h_factor, d);
  const std::size_t n = active ? active->size() : p.size();
  std::uint64_t n_omega = 0, n_hmax = 0, n_hmin = 0;
#pragma omp parallel for schedule(dynamic, 64) reduction(+ : n_omega, n_hmax, n_hmin)
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t i = active ? (*active)[k] : k;
    const double m_i = p.mass[i];
    double h = std::clamp(p.smoothing_length[i], c.h_min, c.h_max);
    double lo = c.h_min, hi = c.h_max;
    double rho = 0, dsum = 0;  // sum m W and sum m dW/dh at h
    bool capped = false;
    // Candidates within a radius a little beyond the support are gathered
    // once and reused by the iterations (gathered again only if h outgrows it).
    auto& cand = candidates_scratch();
    double gathered = 0;
    for (int iter = 0; iter < 100; ++iter) {
      if (K::kSupport * h > gathered) {
        gathered = std::min(1.1 * K::kSupport * h, K::kSupport * c.h_max * (1 + 1e-12));
        gathered = std::max(gathered, K::kSupport * h);
        cand.clear();
        levels.gather(p, p.x[i], p.y[i], p.z[i], gathered, i,
                      [&](std::size_t j, double, double, double, double r2) {
                        cand.push_back({std::sqrt(r2), p.mass[j]});
                      });
      }
      const double inv_h = 1.0 / h, norm = W.sigma * W.inv_pow(inv_h);
      // Self term: W(0, h) and dW(0, h)/dh = -d W(0, h) / h.
      rho = m_i * norm * K::w(0.0);
      dsum = -d * rho * inv_h;
      for (const auto& [r, m_j] : cand) {
        const double q = r * inv_h;
        if (q >= K::kSupport) continue;
        const double w = K::w(q);
        rho += m_j * norm * w;
        // dW/dh = -(sigma / h^(d+1)) (d w + q w')
        dsum -= m_j * norm * inv_h * (d * w + q * K::dw_dq(q));
      }
      const double rho_h = m_i * eta_d * norm / W.sigma;  // m (eta/h)^d
      const double f = rho - rho_h;
      if ((f < 0 && h >= c.h_max) || (f > 0 && h <= c.h_min)) {
        capped = true;
        ++(f < 0 ? n_hmax : n_hmin);
        break;
      }
      if (f < 0) lo = h; else hi = h;
      const double fp = dsum + d * rho_h * inv_h;
      double h_new = fp > 0 ? h - f / fp : -1.0;
      if (!(h_new > lo && h_new < hi)) {
        // Outside the bracket: try a bound itself if the root may lie beyond
        // it (so a capped particle ends exactly on the cap), else bisect.
        if (f < 0 && hi == c.h_max) h_new = c.h_max;
        else if (f > 0 && lo == c.h_min && c.h_min > 0) h_new = c.h_min;
        else h_new = 0.5 * (lo + hi);
      }
      const bool done = std::abs(h_new - h) < c.h_tolerance * h;

      if (done) break;  // rho and Omega are those at h, which is within tolerance of the root
      h = h_new;
    }
    double omega = 1.0;
    if (!capped) omega = 1.0 + h / (d * rho) * dsum;
    // Omega -> 0 would blow up the pressure force: a guard for pathological
    // clumps, counted (HydroFloors) so that a run says when it bound.
    if (omega < 0.1) {
      omega = 0.1;
      ++n_omega;
    }
    p.smoothing_length[i] = h;
    p.grad_h[i] = omega;
    p.density[i] = rho;
    p.pressure[i] = (c.gamma - 1.0) * rho * p.internal_energy[i];
    p.sound_speed[i] = std::sqrt(c.gamma * p.pressure[i] / rho);
  }
  floors.omega_floor += n_omega;
  floors.h_max += n_hmax;
  floors.h_min += n_hmin;
}

// Eq. 18 with the particle's own h_i: V_ab = sum_j m_j (v_j - v_i)_a / rho_j dW(r_ij, h_i)/dx_b,
// then Eqs. 19 and 16 as in gradient_pass.
template <class K>
void adaptive_gradient_pass(Particles& p, const LevelGrid& levels, ViscousState& vs, const HydroConfig& c,
                            const ActiveSet* active) {
  const KernelOfH<K> W(c.dimensions);
  vs.resize(p.size());
  const std::size_t n = active ? active->size() : p.size();
#pragma omp parallel for schedule(dynamic, 64)
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t i = active ? (*active)[k] : k;
    const double h = p.smoothing_length[i], inv_h = 1.0 / h;
    double V[3][3] = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
    levels.gather(p, p.x[i], p.y[i], p.z[i], K::kSupport * h, i,
                  [&](std::size_t j, double dx, double dy, double dz, double r2) {
                    add_velocity_gradient(V, p, i, j, p.mass[j] / p.density[j] * W.grad_over_r(std::sqrt(r2), inv_h),
                                          dx, dy, dz);
                  });
    store_stress(p, vs, c, i, V);
  }
}

// The momentum and energy equations with variable h and the grad-h terms
// (Price 2012 Eqs. 34-35 in the paper's notation):
//   dv_i/dt = -sum_j m_j [p_i/(Omega_i rho_i^2) grad W(h_i) + p_j/(Omega_j rho_j^2) grad W(h_j)
//                         + eta_ij (p_i/rho_i^2 + p_j/rho_j^2) mean(grad W)]
//   deps_i/dt = sum_j m_j [p_i/(Omega_i rho_i^2) v_ij.grad W(h_i) + eta_ij/2 (...) v_ij.mean(grad W)]
// The artificial viscosity is the paper's Eq. 14 (eta_ij scaling the pressure
// term, Eq. 13 with h_ij = (h_i + h_j)/2) on the mean kernel gradient. Every
// pair term is antisymmetric, so momentum and total energy are conserved pair
// by pair as with fixed h; with h_i = h_j = h and Omega = 1 this is force_pass.
template <class K, bool AV, bool Viscous>
void adaptive_force_pass(Particles& p, const LevelGrid& levels, ViscousState& vs, const HydroConfig& c,
                         const ActiveSet* active) {
  const KernelOfH<K> W(c.dimensions);
  const std::size_t n = active ? active->size() : p.size();
#pragma omp parallel for schedule(dynamic, 64)
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t i = active ? (*active)[k] : k;
    const double rho_i = p.density[i], p_i = p.pressure[i], c_i = p.sound_speed[i];
    const double h_i = p.smoothing_length[i], inv_hi = 1.0 / h_i;
    const double A_i = p_i / (p.grad_h[i] * rho_i * rho_i), Pi_term = p_i / (rho_i * rho_i);
    const double vxi = p.vx[i], vyi = p.vy[i], vzi = p.vz[i];
    double ax = 0, ay = 0, az = 0, du = 0, heat = 0, vsig_max = c_i;
    double Si[6] = {0, 0, 0, 0, 0, 0};
    if constexpr (Viscous) {
      Si[0] = vs.sxx[i]; Si[1] = vs.syy[i]; Si[2] = vs.szz[i];
      Si[3] = vs.sxy[i]; Si[4] = vs.sxz[i]; Si[5] = vs.syz[i];
    }
    LimiterGather lim;
    levels.pairs(p, i, K::kSupport * h_i, [&](std::size_t j, double dx, double dy, double dz, double r2) {
      const double r = std::sqrt(r2);
      const double h_j = p.smoothing_length[j];
      const double fi = W.grad_over_r(r, inv_hi), fj = W.grad_over_r(r, 1.0 / h_j);
      if (fi == 0.0 && fj == 0.0) return;
      double v_sig = std::max(c_i, p.sound_speed[j]);
      const double vx = vxi - p.vx[j], vy = vyi - p.vy[j], vz = vzi - p.vz[j];
      const double v_dot_r = vx * dx + vy * dy + vz * dz;
      const double m_j = p.mass[j];
      const double rho_j = p.density[j], p_j = p.pressure[j];
      const double A_j = p_j / (p.grad_h[j] * rho_j * rho_j);
      double f = A_i * fi + A_j * fj;  // pressure, grad-h corrected
      double e = A_i * fi;
      if constexpr (AV) {
        if (v_dot_r < 0) {
          const double h_ij = 0.5 * (h_i + h_j);
          const double mu = pair::av_mu(h_ij, v_dot_r, c_i, p.sound_speed[j], r2, c.xi_factor * h_ij * h_ij);
          const double eta = pair::av_eta(mu, c.alpha, c.beta);
          const double av = eta * (Pi_term + p_j / (rho_j * rho_j)) * 0.5 * (fi + fj);
          f += av;
          e += 0.5 * av;
          heat += 0.5 * m_j * av * v_dot_r;
          v_sig = pair::signal_speed(c_i, p.sound_speed[j], eta, -v_dot_r / r);
          vsig_max = std::max(vsig_max, v_sig);
        }
      }
      if (c.limiter) lim.visit(p, j, c.courant * h_j, v_sig);
      ax -= m_j * f * dx;
      ay -= m_j * f * dy;
      az -= m_j * f * dz;
      du += m_j * e * v_dot_r;
      if constexpr (Viscous) {
        // Eq. 20 with each stress on its own particle's kernel gradient.
        const double gix = fi * dx, giy = fi * dy, giz = fi * dz;
        const double gjx = fj * dx, gjy = fj * dy, gjz = fj * dz;
        const double sgx = Si[0] * gix + Si[3] * giy + Si[4] * giz;
        const double sgy = Si[3] * gix + Si[1] * giy + Si[5] * giz;
        const double sgz = Si[4] * gix + Si[5] * giy + Si[2] * giz;
        ax += m_j * (sgx + vs.sxx[j] * gjx + vs.sxy[j] * gjy + vs.sxz[j] * gjz);
        ay += m_j * (sgy + vs.sxy[j] * gjx + vs.syy[j] * gjy + vs.syz[j] * gjz);
        az += m_j * (sgz + vs.sxz[j] * gjx + vs.syz[j] * gjy + vs.szz[j] * gjz);
        const double q_visc = -m_j * (vx * sgx + vy * sgy + vz * sgz);
        du += q_visc;
        heat += q_visc;
      }
    });
    if (c.limiter) p.tick_neighbour[i] = lim.shortest;
    store_forces<Viscous>(p, vs, c, i, h_i, ax, ay, az, du, heat, vsig_max);
  }
}

template <class K>
void compose_adaptive(const HydroConfig& c, Hydro::AdaptiveDensityPass& density, Hydro::AdaptivePass& gradient,
                      Hydro::AdaptivePass& force) {
  density = [c](Particles& p, const LevelGrid& g, const ActiveSet* a, HydroFloors& fl) { adaptive_density_pass<K>(p, g, c, a, fl); };
  gradient = nullptr;
  if (c.physical_viscosity)
    gradient = [c](Particles& p, const LevelGrid& g, ViscousState& vs, const ActiveSet* a) { adaptive_gradient_pass<K>(p, g, vs, c, a); };
  if (c.artificial_viscosity && c.physical_viscosity)
    force = [c](Particles& p, const LevelGrid& g, ViscousState& vs, const ActiveSet* a) { adaptive_force_pass<K, true, true>(p, g, vs, c, a); };
  else if (c.artificial_viscosity)
    force = [c](Particles& p, const LevelGrid& g, ViscousState& vs, const ActiveSet* a) { adaptive_force_pass<K, true, false>(p, g, vs, c, a); };
  else if (c.physical_viscosity)
    force = [c](Particles& p, const LevelGrid& g, ViscousState& vs, const ActiveSet* a) { adaptive_force_pass<K, false, true>(p, g, vs, c, a); };
  else
    force = [c](Particles& p, const LevelGrid& g, ViscousState& vs, const ActiveSet* a) { adaptive_force_pass<K, false, false>(p, g, vs, c, a); };
}

template <class K>
void compose(const HydroConfig& c,
             Hydro::DensityPass& density, Hydro::ViscousPass& gradient, Hydro::ViscousPass& force) {
  const Kernel<K> W(c.h, c.dimensions);
  density = [W, c](Particles& p, const NeighbourGrid& g, const ActiveSet* a) { density_pass<K>(p, g, W, c.gamma, a); };
  if (c.physical_viscosity)
    gradient = [W, c](Particles& p, const NeighbourGrid& g, ViscousState& vs, const ActiveSet* a) { gradient_pass<K>(p, g, W, vs, c, a); };
  else
    gradient = nullptr;
  if (c.artificial_viscosity && c.physical_viscosity)
    force = [W, c](Particles& p, const NeighbourGrid& g, ViscousState& vs, const ActiveSet* a) { force_pass<K, true, true>(p, g, W, vs, c, a); };
  else if (c.artificial_viscosity)
    force = [W, c](Particles& p, const NeighbourGrid& g, ViscousState& vs, const ActiveSet* a) { force_pass<K, true, false>(p, g, W, vs, c, a); };
  else if (c.physical_viscosity)
    force = [W, c](Particles& p, const NeighbourGrid& g, ViscousState& vs, const ActiveSet* a) { force_pass<K, false, true>(p, g, W, vs, c, a); };
  else
    force = [W, c](Particles& p, const NeighbourGrid& g, ViscousState& vs, const ActiveSet* a) { force_pass<K, false, false>(p, g, W, vs, c, a); };
}

}  // namespace

Hydro::Hydro(const HydroConfig& c) : cfg_(c) {
  if (c.adaptive_h) {
    if (c.kernel == KernelKind::kM4CubicSpline) compose_adaptive<M4CubicSpline>(c, adaptive_density_, adaptive_gradient_, adaptive_force_);
    else if (c.dimensions == 1) compose_adaptive<WendlandC2Line>(c, adaptive_density_, adaptive_gradient_, adaptive_force_);
    else compose_adaptive<WendlandC2>(c, adaptive_density_, adaptive_gradient_, adaptive_force_);
    return;
  }
  if (c.kernel == KernelKind::kM4CubicSpline) compose<M4CubicSpline>(c, density_pass_, gradient_pass_, force_pass_);
  else if (c.dimensions == 1) compose<WendlandC2Line>(c, density_pass_, gradient_pass_, force_pass_);
  else compose<WendlandC2>(c, density_pass_, gradient_pass_, force_pass_);
}

void Hydro::compute_density(Particles& p, const NeighbourGrid& grid) {
  floors_ = {};
  if (cfg_.adaptive_h) {
    levels_.build(p, cfg_.domain);
    adaptive_density_(p, levels_, nullptr, floors_);
    return;
  }
  density_pass_(p, grid, nullptr);
}

void Hydro::compute(Particles& p, const NeighbourGrid& grid, const ActiveSet* active) {
  if (cfg_.adaptive_h) {
    // Levels from the h of the last step (a good guess); after the density
    // pass has moved h, each level's support is refreshed so the pair search
    // stays exact.
    floors_ = {};
    levels_.build(p, cfg_.domain);
    adaptive_density_(p, levels_, active, floors_);
    levels_.update_support(p);
    if (adaptive_gradient_) adaptive_gradient_(p, levels_, visc_, nullptr);
    adaptive_force_(p, levels_, visc_, active);
    return;
  }
  density_pass_(p, grid, active);
  // The stress of every particle is recomputed (from its current, predicted
  // velocity): active particles need their inactive neighbours' stresses, and
  // per-index state would not survive the removals between block substeps.
  if (gradient_pass_) gradient_pass_(p, grid, visc_, nullptr);
  force_pass_(p, grid, visc_, active);
}

double Hydro::kernel_w(double r) const {
  if (cfg_.kernel == KernelKind::kM4CubicSpline) return Kernel<M4CubicSpline>(cfg_.h, cfg_.dimensions).W(r);
  if (cfg_.dimensions == 1) return Kernel<WendlandC2Line>(cfg_.h, cfg_.dimensions).W(r);
  return Kernel<WendlandC2>(cfg_.h, cfg_.dimensions).W(r);
}

}  // namespace sphdisc
