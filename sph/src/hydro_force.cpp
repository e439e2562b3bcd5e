// The force pass: per active particle, the sums over its neighbour pairs of
// the terms in Terms (hydro_terms.hpp), the time-step limiter's gather, and
// the Courant (and viscous) step limit.
#include "hydro_passes.hpp"

namespace sphdisc::hydro_detail {

template <class S, class Terms>
void force_pass(Particles& p, const typename S::Search& search, const S& s, ViscousState& vs,
                const HydroConfig& c, const ActiveSet* active) {
  const std::size_t n = active ? active->size() : p.size();
  if constexpr (!Terms::kPressure)
    for (auto* v : {&vs.ax, &vs.ay, &vs.az, &vs.du}) v->resize(p.size());
#pragma omp parallel for schedule(dynamic, S::kChunk)
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t i = active ? (*active)[k] : k;
    const Centre ci = s.centre(p, i);
    const double rho_i = p.density[i], p_i = p.pressure[i], c_i = p.sound_speed[i];
    const double Pi = p_i / (rho_i * rho_i);
    const PressureOf own{rho_i, p_i, Pi, s.pressure_factor(p, i, Pi)};
    const double vxi = p.vx[i], vyi = p.vy[i], vzi = p.vz[i];
    ForceSums sums;
    double vsig_max = c_i;
    double Si[6] = {0, 0, 0, 0, 0, 0};
    if constexpr (Terms::kPhysicalViscosity) {
      Si[0] = vs.sxx[i]; Si[1] = vs.syy[i]; Si[2] = vs.szz[i];
      Si[3] = vs.sxy[i]; Si[4] = vs.sxz[i]; Si[5] = vs.syz[i];
    }
    LimiterGather lim;
    s.pairs(search, p, i, ci, [&](std::size_t j, double dx, double dy, double dz, double r2) {
      typename S::Pair g;
      if (!s.pair(p, j, ci, r2, g)) return;
      double v_sig = std::max(c_i, p.sound_speed[j]);
      const PairKinematics kin{dx, dy, dz, vxi - p.vx[j], vyi - p.vy[j], vzi - p.vz[j], p.mass[j]};
      double eta = 0.0;
      bool approaching = false;
      if constexpr (Terms::kArtificialViscosity) {
        const double v_dot_r = kin.v_dot_r();
        if (v_dot_r < 0) {
          approaching = true;
          const double mu = pair::av_mu(g.h_ij(), v_dot_r, c_i, p.sound_speed[j], r2, g.xi_ij());
          eta = pair::av_eta(mu, c.alpha, c.beta);
          v_sig = pair::signal_speed(c_i, p.sound_speed[j], eta, -v_dot_r / g.r);
          vsig_max = std::max(vsig_max, v_sig);
        }
      }
      if (Terms::kPressure && c.limiter) lim.visit(p, j, c.courant * g.h_j(), v_sig);
      if constexpr (Terms::kPressure) add_pressure(g, kin, own, p, j, eta, approaching, sums);
      if constexpr (Terms::kPhysicalViscosity) add_stress(g, kin, Si, vs, j, sums);
    });
    if constexpr (Terms::kPressure) {
      if (c.limiter) p.tick_neighbour[i] = lim.shortest;
      store_forces<Terms::kPhysicalViscosity>(p, vs, c, i, ci.h, sums, vsig_max);
    } else {
      store_viscous_rates(vs, i, sums);
    }
  }
}

// The term sets Hydro composes (pressure with or without each viscosity)
// and the physical viscosity alone.
#define SPHDISC_FORCE_PASS_TERMS(S, P, AV, PV)                                                        \
  template void force_pass<S, TermSet<P, AV, PV>>(Particles&, const typename S::Search&, const S&, \
                                                  ViscousState&, const HydroConfig&, const ActiveSet*);
#define SPHDISC_FORCE_PASS(S)                       \
  SPHDISC_FORCE_PASS_TERMS(S, true, false, false) \
  SPHDISC_FORCE_PASS_TERMS(S, true, true, false)  \
  SPHDISC_FORCE_PASS_TERMS(S, true, false, true)  \
  SPHDISC_FORCE_PASS_TERMS(S, true, true, true)   \
  SPHDISC_FORCE_PASS_TERMS(S, false, false, true)
SPHDISC_HYDRO_SMOOTHINGS(SPHDISC_FORCE_PASS)

}  // namespace sphdisc::hydro_detail
