// The force pass: per active particle, the sums over its neighbour pairs of
// the terms in Terms (hydro_terms.hpp), the time-step limiter's gather, and
// the Courant (and viscous) step limit.
//
// Where the density pass listed i's neighbours, the pressure and viscosity
// terms are evaluated a block of listed pairs at a time (the neighbours'
// fields gathered, then one loop without branches that the compiler
// vectorises) and then added to i's sums one pair at a time in the list's
// order: the same sums, bitwise, as evaluating pair by pair.
#include <algorithm>
#include <cstdint>
#include <limits>
#include <type_traits>

#include "hydro_passes.hpp"
#include "vector_clones.hpp"

namespace sphdisc::hydro_detail {
namespace {

template <class S>
constexpr bool kGradH = std::is_same_v<typename S::Pair, GradHPair>;

template <class S>
inline NeighbourOf neighbour_of(const Particles& p, std::size_t j) {
  return {p.density[j], p.pressure[j], p.sound_speed[j], kGradH<S> ? p.grad_h[j] : 1.0};
}

// What every pair of particle i needs of i.
struct Own {
  Centre ci;
  PressureOf pr;
  double c, vx, vy, vz;
  double x, y, z;  // r_i - r_j from these where the list holds no separations
};

// One pair's terms (pressure and artificial viscosity), its signal speed for
// the Courant limit (0 unless it raises it: receding pairs do not) and for the
// limiter; `valid` false where the pair contributes nothing.
struct ListedPair {
  PairTerms t;
  double vsig_raise, v_sig;
  bool valid;
};
template <class S, class Terms>
inline ListedPair pair_terms(const S& s, double alpha, double beta, const Own& o, double dx, double dy, double dz,
                             double r2, double h_j, double m_j, double vx_j, double vy_j, double vz_j,
                             const NeighbourOf& nj) {
  ListedPair out;
  typename S::Pair g;
  out.valid = s.pair(h_j, o.ci, r2, g);
  const PairKinematics kin{dx, dy, dz, o.vx - vx_j, o.vy - vy_j, o.vz - vz_j, m_j};
  PairViscosity av;
  av.v_sig = std::max(o.c, nj.c);
  if constexpr (Terms::kArtificialViscosity) av = artificial_viscosity(g, kin, o.c, nj.c, r2, alpha, beta);
  out.v_sig = av.v_sig;
  out.vsig_raise = av.approaching ? av.v_sig : 0.0;
  out.t = pressure_terms(g, kin, o.pr, nj, av.eta, av.approaching);
  return out;
}

constexpr std::size_t kBlock = 32;

// i's listed pairs (r2 < r2max) a block at a time, into `sums`. The policy
// and constants are copied into locals so that the compiler sees that the
// block's stores cannot change them (else it keeps the loop scalar). Under
// adaptive h a list holds the candidates of a radius beyond both supports
// (about 1.33 per neighbour in a uniform box): every one is evaluated, and
// those outside both supports add 0 (cheaper, at AVX-512 width, than a pass
// selecting the neighbours first: measured). At the CPU's vector width
// (vector_clones.hpp).
template <class S, class Terms>
SPHDISC_VECTOR_CLONES void listed_pairs(Particles& p, const S& policy, const HydroConfig& c, const Own& own,
                                        const NeighbourList::View& v, double r2max, ForceSums& sums,
                                        double& vsig_max, LimiterGather& lim) {
  const S s = policy;
  const Own o = own;
  const double alpha = c.alpha, beta = c.beta, courant = c.courant;
  const double h_one = kGradH<S> ? 0.0 : s.h_of(p, 0);  // fixed h: every h_j
  const double *mass = p.mass.data(), *rho = p.density.data(), *pre = p.pressure.data(),
               *cs = p.sound_speed.data(), *vx = p.vx.data(), *vy = p.vy.data(), *vz = p.vz.data(),
               *hs = p.smoothing_length.data(), *omega = p.grad_h.data();
  const double *px = p.x.data(), *py = p.y.data(), *pz = p.z.data();
  const NeighbourList::View list = v;  // (a local: the block's stores cannot change its images)
  const bool stored = list.dx != nullptr;
  // The neighbours' fields, gathered (SoA), and each pair's terms.
  alignas(64) double gm[kBlock], grho[kBlock], gp[kBlock], gc[kBlock], gvx[kBlock], gvy[kBlock], gvz[kBlock],
      gh[kBlock], gomega[kBlock];
  alignas(64) double tax[kBlock], tay[kBlock], taz[kBlock], tdu[kBlock], theat[kBlock], traise[kBlock],
      tvsig[kBlock], tok[kBlock];  // tok: 1 for a pair that contributes (a double: a byte would keep the loop scalar)
  alignas(64) double glen[kBlock], twake[kBlock];  // the limiter's: neighbour step lengths, candidate pushes
  alignas(64) double sx[kBlock], sy[kBlock], sz[kBlock];  // r_i - r_j where the list holds none
  const std::uint64_t* tlen = p.tick_length.data();
  // The sums in locals (in `sums` the compiler keeps them in memory, a
  // store and a reload per pair).
  double ax = sums.ax, ay = sums.ay, az = sums.az, du = sums.du, heat = sums.heat, vmax = vsig_max;
  std::size_t next = 0;  // the first list entry not yet taken into a block
  while (next < v.count) {
    const std::size_t m = std::min(kBlock, v.count - next);
    const std::uint32_t* jj = v.j + next;
    const double* r2 = v.r2 + next;
    const double *dx = sx, *dy = sy, *dz = sz;
    if (stored) {
      dx = v.dx + next;
      dy = v.dy + next;
      dz = v.dz + next;
    } else {
      // The list's producer's expressions: the same bits.
      for (std::size_t k = 0; k < m; ++k) {
        const std::size_t j = jj[k];
        sx[k] = list.separation(0, o.x, px[j]);
        sy[k] = list.separation(1, o.y, py[j]);
        sz[k] = list.separation(2, o.z, pz[j]);
      }
    }
    next += m;
    for (std::size_t k = 0; k < m; ++k) {
      const std::size_t j = jj[k];
      gm[k] = mass[j];
      grho[k] = rho[j];
      gp[k] = pre[j];
      gc[k] = cs[j];
      gvx[k] = vx[j];
      gvy[k] = vy[j];
      gvz[k] = vz[j];
      if constexpr (kGradH<S>) {
        gh[k] = hs[j];
        gomega[k] = omega[j];
      }
    }
#pragma GCC ivdep
    for (std::size_t k = 0; k < m; ++k) {
      const NeighbourOf nj{grho[k], gp[k], gc[k], kGradH<S> ? gomega[k] : 1.0};
      const double h_j = kGradH<S> ? gh[k] : 0.0;
      const ListedPair lp =
          pair_terms<S, Terms>(s, alpha, beta, o, dx[k], dy[k], dz[k], r2[k], h_j, gm[k], gvx[k], gvy[k], gvz[k], nj);
      const bool use = lp.valid & (r2[k] < r2max);
      tax[k] = use ? lp.t.ax : 0.0;
      tay[k] = use ? lp.t.ay : 0.0;
      taz[k] = use ? lp.t.az : 0.0;
      tdu[k] = use ? lp.t.du : 0.0;
      if constexpr (Terms::kDissipation) theat[k] = use ? lp.t.heat : 0.0;
      traise[k] = use ? lp.vsig_raise : 0.0;
      tvsig[k] = lp.v_sig;  // the limiter's dt = C h_j / v_sig is divided out only where it may wake j
      tok[k] = use ? 1.0 : 0.0;
    }
    // In the list's order (adding 0 for a skipped pair leaves a sum as it is).
    for (std::size_t k = 0; k < m; ++k) {
      ax += tax[k];
      ay += tay[k];
      az += taz[k];
      du += tdu[k];
      if constexpr (Terms::kDissipation) heat += theat[k];
      vmax = std::max(vmax, traise[k]);
    }
    if (Terms::kPressure && c.limiter) {
      // LimiterGather::visit_dt a block at a time: the neighbours' step
      // lengths gathered (exact in a double: at most 2^30 ticks), the
      // shortest and the wake test without branches, then the few pushes.
      // The test len tick > ratio C h_j / v_sig is first taken without the
      // division, as len tick v_sig > ratio C h_j with room far beyond its
      // rounding (a superset of the pairs that wake), and the few candidates
      // then take the exact test on dt itself: the same pushes, no division
      // per pair.
      const double tick = lim.tick, ratio = lim.ratio, room = ratio * courant * (1 - 1e-9);
      for (std::size_t k = 0; k < m; ++k) glen[k] = static_cast<double>(tlen[jj[k]]);
      // The shortest as an int32 minimum (a length is at most 2^30 ticks)
      // and the flags as an int32 or: reductions the compiler vectorises,
      // where a double minimum stays scalar (for the order of NaN and signed
      // zeros; the lengths are integers, exact either way).
      std::int32_t shortest = std::numeric_limits<std::int32_t>::max();
      std::int32_t any = 0, seen = 0;
      for (std::size_t k = 0; k < m; ++k) {
        const bool ok = tok[k] != 0.0;
        seen |= ok;
        const double len = glen[k], h_j = kGradH<S> ? gh[k] : h_one;
        const std::int32_t whole = static_cast<std::int32_t>(len);
        // whole where the pair counts, else the largest int32 (whole >= 0):
        // as a mask, since a selected operand keeps the minimum scalar.
        const std::int32_t skip = -static_cast<std::int32_t>(!(ok & (len > 0)));
        shortest = std::min(shortest, whole | (skip & std::numeric_limits<std::int32_t>::max()));
        const std::int32_t wake = ok & (len * tick * tvsig[k] > room * h_j);
        twake[k] = wake ? 1.0 : 0.0;
        any |= wake;
      }
      if (seen != 0) lim.seen = true;
      if (shortest < std::numeric_limits<std::int32_t>::max())
        lim.shortest = std::min(lim.shortest, static_cast<std::uint64_t>(shortest));
      if (any != 0)
        for (std::size_t k = 0; k < m; ++k) {
          if (twake[k] == 0.0) continue;
          const double dt = courant * (kGradH<S> ? gh[k] : h_one) / tvsig[k];  // LimiterGather::visit's dt
          if (lim.wakes(glen[k], dt)) LimiterGather::push(p, jj[k], dt);
        }
    }
  }
  sums.ax = ax;
  sums.ay = ay;
  sums.az = az;
  sums.du = du;
  sums.heat = heat;
  vsig_max = vmax;
}

}  // namespace

template <class S, class Terms>
void force_pass(Particles& p, const typename S::Search& search, const S& s, ViscousState& vs,
                const HydroConfig& c, const ActiveSet* active) {
  const std::size_t n = active ? active->size() : p.size();
  if constexpr (!Terms::kPressure)
    for (auto* v : {&vs.ax, &vs.ay, &vs.az, &vs.du}) v->resize(p.size());
  auto one = [&](std::size_t k) {
    const std::size_t i = active ? (*active)[k] : k;
    const Centre ci = s.centre(p, i);
    const double rho_i = p.density[i], p_i = p.pressure[i], c_i = p.sound_speed[i];
    const double Pi = p_i / (rho_i * rho_i);
    const Own own{ci, {rho_i, p_i, Pi, s.pressure_factor(p, i, Pi)}, c_i, p.vx[i], p.vy[i], p.vz[i],
                  p.x[i], p.y[i], p.z[i]};
    ForceSums sums;
    double vsig_max = c_i;
    double Si[6] = {0, 0, 0, 0, 0, 0};
    if constexpr (Terms::kPhysicalViscosity) {
      Si[0] = vs.sxx[i]; Si[1] = vs.syy[i]; Si[2] = vs.szz[i];
      Si[3] = vs.sxy[i]; Si[4] = vs.sxz[i]; Si[5] = vs.syz[i];
    }
    LimiterGather lim{c.limiter_tick, c.limiter_ratio};
    // One pair at a time: the pairs not listed, and every pair with the stress term.
    auto one_pair = [&](std::size_t j, double dx, double dy, double dz, double r2) {
      typename S::Pair g;
      if (!s.pair(p, j, ci, r2, g)) return;
      const PairKinematics kin{dx, dy, dz, own.vx - p.vx[j], own.vy - p.vy[j], own.vz - p.vz[j], p.mass[j]};
      const NeighbourOf nj = neighbour_of<S>(p, j);
      PairViscosity av;
      av.v_sig = std::max(c_i, nj.c);
      if constexpr (Terms::kArtificialViscosity) {
        av = artificial_viscosity(g, kin, c_i, nj.c, r2, c.alpha, c.beta);
        if (av.approaching) vsig_max = std::max(vsig_max, av.v_sig);
      }
      if (Terms::kPressure && c.limiter) lim.visit(p, j, c.courant * g.h_j(), av.v_sig);
      if constexpr (Terms::kPressure) pressure_terms(g, kin, own.pr, nj, av.eta, av.approaching).add_to(sums);
      if constexpr (Terms::kPhysicalViscosity) add_stress(g, kin, Si, vs, j, sums);
    };
    NeighbourList::View v;
    double r2max;
    if (Terms::kPressure && !Terms::kPhysicalViscosity && s.listed(search, i, ci, v, r2max)) {
      if constexpr (Terms::kPressure && !Terms::kPhysicalViscosity)
        listed_pairs<S, Terms>(p, s, c, own, v, r2max, sums, vsig_max, lim);
      s.beyond_list(search, p, i, ci, one_pair);
    } else {
      s.pairs(search, p, i, ci, one_pair);
    }
    if constexpr (Terms::kPressure) {
      if (c.limiter) p.tick_neighbour[i] = lim.stored();
      store_forces<Terms::kPhysicalViscosity, Terms::kDissipation>(p, vs, c, i, ci.h, sums, vsig_max);
    } else {
      store_viscous_rates(vs, i, sums);
    }
  };
  team_for(n, one, S::kChunk);
}

// The term sets Hydro composes (pressure with or without each viscosity,
// each with or without the dissipation rate) and the physical viscosity alone.
#define SPHDISC_FORCE_PASS_TERMS(S, P, AV, PV, D)                                                        \
  template void force_pass<S, TermSet<P, AV, PV, D>>(Particles&, const typename S::Search&, const S&, \
                                                     ViscousState&, const HydroConfig&, const ActiveSet*);
#define SPHDISC_FORCE_PASS_PRESSURE(S, AV, PV)     \
  SPHDISC_FORCE_PASS_TERMS(S, true, AV, PV, false) \
  SPHDISC_FORCE_PASS_TERMS(S, true, AV, PV, true)
#define SPHDISC_FORCE_PASS(S)                     \
  SPHDISC_FORCE_PASS_PRESSURE(S, false, false)    \
  SPHDISC_FORCE_PASS_PRESSURE(S, true, false)     \
  SPHDISC_FORCE_PASS_PRESSURE(S, false, true)     \
  SPHDISC_FORCE_PASS_PRESSURE(S, true, true)      \
  SPHDISC_FORCE_PASS_TERMS(S, false, false, true, false)
SPHDISC_HYDRO_SMOOTHINGS(SPHDISC_FORCE_PASS)

}  // namespace sphdisc::hydro_detail
