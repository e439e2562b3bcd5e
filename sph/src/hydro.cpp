#include "sphdisc/hydro.hpp"

#include <algorithm>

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
  return c;
}

void ViscousState::resize(std::size_t n) {
  for (auto* v : {&sxx, &syy, &szz, &sxy, &sxz, &syz, &nu}) v->assign(n, 0.0);
}


namespace {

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

// Eq. 18 in difference form, V_ab = sum_j m_j (v_j - v_i)_a / rho_j dW_ij/dx_b
// (exact zero for uniform flow, design.md), then the shear of Eq. 19 and the
// stress of Eq. 16, stored divided by rho_i^2 as Eq. 20 uses it.
template <class K>
void gradient_pass(Particles& p, const NeighbourGrid& grid, const Kernel<K>& W, ViscousState& vs,
                   const HydroConfig& c, const ActiveSet* active) {
  vs.resize(p.size());
  const std::size_t n = active ? active->size() : p.size();
  const double trace_factor = 2.0 / c.dimensions;  // 2/3 in 3D (Eq. 17)
#pragma omp parallel for schedule(dynamic, 256)
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t i = active ? (*active)[k] : k;
    double V[3][3] = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
    grid.for_each_neighbour(p, p.x[i], p.y[i], p.z[i], i,
                            [&](std::size_t j, double dx, double dy, double dz, double r2) {
                              if (r2 <= 0) return;
                              const double r = std::sqrt(r2);
                              const double f = p.mass[j] / p.density[j] * W.dW_dr(r) / r;
                              const double g[3] = {f * dx, f * dy, f * dz};
                              const double dv[3] = {p.vx[j] - p.vx[i], p.vy[j] - p.vy[i], p.vz[j] - p.vz[i]};
                              for (int a = 0; a < 3; ++a)
                                for (int b = 0; b < 3; ++b) V[a][b] += dv[a] * g[b];
                            });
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
    double ax = 0, ay = 0, az = 0, du = 0, vsig_max = c_i;
    double Si[6] = {0, 0, 0, 0, 0, 0};
    if constexpr (Viscous) {
      Si[0] = vs.sxx[i]; Si[1] = vs.syy[i]; Si[2] = vs.szz[i];
      Si[3] = vs.sxy[i]; Si[4] = vs.sxz[i]; Si[5] = vs.syz[i];
    }
    grid.for_each_neighbour(p, p.x[i], p.y[i], p.z[i], i,
                            [&](std::size_t j, double dx, double dy, double dz, double r2) {
      if (r2 <= 0) return;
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
          vsig_max = std::max(vsig_max, pair::signal_speed(c_i, p.sound_speed[j], eta, -v_dot_r / r));
        }
      }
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
        du -= m_j * (vx * sgx + vy * sgy + vz * sgz);
      }
    });
    p.ax[i] = ax;
    p.ay[i] = ay;
    p.az[i] = az;
    p.du_dt[i] = du;
    double dt = c.courant * h / vsig_max;
    if constexpr (Viscous)
      if (vs.nu[i] > 0) dt = std::min(dt, c.viscous_factor * h * h / vs.nu[i]);
    p.dt_limit[i] = dt;
  }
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
  if (c.kernel == KernelKind::kM4CubicSpline) compose<M4CubicSpline>(c, density_pass_, gradient_pass_, force_pass_);
  else if (c.dimensions == 1) compose<WendlandC2Line>(c, density_pass_, gradient_pass_, force_pass_);
  else compose<WendlandC2>(c, density_pass_, gradient_pass_, force_pass_);
}

void Hydro::compute_density(Particles& p, const NeighbourGrid& grid) { density_pass_(p, grid, nullptr); }

void Hydro::compute(Particles& p, const NeighbourGrid& grid, const ActiveSet* active) {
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
