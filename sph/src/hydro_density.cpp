// The density pass: rho_i of Eq. 11 (self term included), with fixed h at the
// paper's h and with adaptive h together with h_i and Omega_i, then the
// equation of state (Eq. 4) and the sound speed.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <utility>
#include <vector>

#include "hydro_passes.hpp"
#include "vector_clones.hpp"

namespace sphdisc::hydro_detail {
namespace {

// How often the adaptive solve held a particle at a floor or bound (HydroFloors).
struct FloorCounts {
  std::uint64_t& omega, & h_max, & h_min;
};

// The sum over i's list, a block of terms at a time (the masses gathered,
// then a loop the compiler vectorises with the kernel in locals, at the
// CPU's vector width), added in the list's order.
template <class K>
SPHDISC_VECTOR_CLONES double listed_density(const Kernel<K>& kernel, const double* mass,
                                            const NeighbourList::View& v, double rho) {
  const Kernel<K> W = kernel;
  constexpr std::size_t kBlock = 32;
  alignas(64) double m[kBlock], t[kBlock];
  for (std::size_t base = 0; base < v.count; base += kBlock) {
    const std::size_t n = std::min(kBlock, v.count - base);
    for (std::size_t k = 0; k < n; ++k) m[k] = mass[v.j[base + k]];
    const double* r2 = v.r2 + base;
    for (std::size_t k = 0; k < n; ++k) t[k] = m[k] * W.W(std::sqrt(r2[k]));
    for (std::size_t k = 0; k < n; ++k) rho += t[k];
  }
  return rho;
}

// Eq. 11 at the one h, over i's neighbours as the scan finds them, recorded
// for the later passes of this evaluation.
template <class K>
double solve_density(const FixedH<K>& s, Particles& p, const ListedGrid& g, const HydroConfig&, std::size_t i,
                     FloorCounts) {
  if (g.kept) g.kept->take(p, i, g.list);
  else g.list.record(g.grid, p, i);
  return listed_density(s.W, p.mass.data(), g.list.view(i), p.mass[i] * s.W.W(0.0));
}

// Per-thread scratch of the h iteration: the candidates' r and m_j (SoA, so
// that the iteration's kernel sums are loops the compiler vectorises).
struct Candidates {
  std::vector<double> r, m;
};
Candidates& candidates_scratch() {
  thread_local Candidates v;
  return v;
}

// rho_i and h_i together (the "grad-h" SPH of Springel & Hernquist 2002; Price
// 2012 Sect. 2.3): h_i = eta (m_i / rho_i)^(1/d) with rho_i = sum_j m_j W(r_ij, h_i)
// (Eq. 11 at h_i), by Newton-Raphson on f(h) = rho(h) - m_i (eta/h)^d kept
// inside a bisection bracket, and Omega_i = 1 - (dh/drho) sum_j m_j dW_ij/dh.
// A particle whose root lies beyond [h_min, h_max] keeps the bound (Omega = 1).
// Stores h_i and Omega_i; returns rho_i. At the CPU's vector width (the
// iteration's blocks of terms; the gather's scan is out of line).
template <class K>
SPHDISC_VECTOR_CLONES double solve_density(const AdaptiveH<K>& s, Particles& p, const ListedLevels& g,
                                           const HydroConfig& c, std::size_t i, FloorCounts floors) {
  const KernelOfH<K>& W = s.W;
  const int d = c.dimensions;
  const double eta_d = s.eta_d;
  const double m_i = p.mass[i];
  double h = std::clamp(p.smoothing_length[i], c.h_min, c.h_max);
  double lo = c.h_min, hi = c.h_max;
  double rho = 0, dsum = 0;  // sum m W and sum m dW/dh at h
  bool capped = false;
  // Candidates within a radius a little beyond the support are gathered
  // once and reused by the iterations (gathered again only if h outgrows it).
  // The last gather is kept as i's list for the later passes (their radius
  // 2 h_i is within it, and the force pass takes from it also the j whose
  // 2 h_j reaches i within the gather's radius), unless the grid wraps at its
  // radius.
  auto& cand = candidates_scratch();
  PairBuffer& buf = g.list.buffer();
  const std::size_t start = buf.used;
  bool keep = false;
  double gathered = 0;
  // On global steps (g.keyed) in key order with minimum-image separations,
  // from the kept lists where they reach (false if they do not and no scan
  // may be made: i is marked outgrown).
  auto gather_at = [&](double hh) {
    gathered = std::min(1.1 * K::kSupport * hh, K::kSupport * c.h_max * (1 + 1e-12));
    gathered = std::max(gathered, K::kSupport * hh);
    buf.used = start;
    if (!g.keyed) {
      g.levels.all().collect_within(p, i, gathered, buf);
      keep = !g.levels.all().wraps(gathered);
      return true;
    }
    keep = true;
    if (g.kept && g.kept->take_within(p, i, gathered, g.slack, buf)) return true;
    if (g.outgrown) {
      g.outgrown[i] = 1;
      return false;
    }
    keyed_collect(g.levels.all(), p, *g.domain, i, gathered, g.by_index, buf);
    return true;
  };
  for (int iter = 0; iter < 100; ++iter) {
    if (K::kSupport * h > gathered) {
      if (!gather_at(h)) return 1.0;  // (density_pass's stores are redone with i)
      const std::size_t nc = buf.used - start;
      cand.r.resize(nc);
      cand.m.resize(nc);
      const double* r2 = buf.r2.data() + start;
      const std::uint32_t* jj = buf.j.data() + start;
      double *cr = cand.r.data(), *cm = cand.m.data();
      for (std::size_t k = 0; k < nc; ++k) cr[k] = std::sqrt(r2[k]);
      for (std::size_t k = 0; k < nc; ++k) cm[k] = p.mass[jj[k]];
    }
    const double inv_h = 1.0 / h, norm = W.sigma * W.inv_pow(inv_h);
    // Self term: W(0, h) and dW(0, h)/dh = -d W(0, h) / h.
    rho = m_i * norm * K::w(0.0);
    dsum = -d * rho * inv_h;
    // A block of terms at a time (a loop without branches: 0 beyond the
    // support), added in the candidates' order: the sums of a loop over
    // the neighbours alone.
    const double dd = d;
    const double* cr = cand.r.data();
    const double* cm = cand.m.data();
    const std::size_t nc = cand.r.size();
    constexpr std::size_t kBlock = 32;
    alignas(64) double tw[kBlock], td[kBlock];
    for (std::size_t base = 0; base < nc; base += kBlock) {
      const std::size_t n = std::min(kBlock, nc - base);
      for (std::size_t k = 0; k < n; ++k) {
        const double q = cr[base + k] * inv_h, m_j = cm[base + k];
        const double w = K::w(q);
        const bool in = q < K::kSupport;
        tw[k] = in ? m_j * norm * w : 0.0;
        // dW/dh = -(sigma / h^(d+1)) (d w + q w')
        td[k] = in ? m_j * norm * inv_h * (dd * w + q * K::dw_dq(q)) : 0.0;
      }
      for (std::size_t k = 0; k < n; ++k) {
        rho += tw[k];
        dsum -= td[k];
      }
    }
    const double rho_h = m_i * eta_d * norm / W.sigma;  // m (eta/h)^d
    const double f = rho - rho_h;
    if ((f < 0 && h >= c.h_max) || (f > 0 && h <= c.h_min)) {
      capped = true;
      ++(f < 0 ? floors.h_max : floors.h_min);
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
  // (Keyed: the cap of 100 iterations may leave h beyond the last gather; a
  // list within the support at that h, as the passes need one.)
  if (g.keyed && K::kSupport * h > gathered && !gather_at(h)) return 1.0;
  double omega = 1.0;
  if (!capped) omega = 1.0 + h / (d * rho) * dsum;
  // Omega -> 0 would blow up the pressure force: a guard for pathological
  // clumps, counted (HydroFloors) so that a run says when it bound.
  if (omega < 0.1) {
    omega = 0.1;
    ++floors.omega;
  }
  p.smoothing_length[i] = h;
  p.grad_h[i] = omega;
  // (The cap of 100 iterations may leave h beyond the last gather: no list.)
  if (keep && K::kSupport * h <= gathered) g.list.set(i, start, gathered);
  else buf.used = start;
  return rho;
}

}  // namespace

template <class S>
void density_pass(Particles& p, const typename S::Search& search, const S& s, const HydroConfig& c,
                  const ActiveSet* active, HydroFloors& floors) {
  const std::size_t n = active ? active->size() : p.size();
  // Each thread's counts, summed after the loop (exact in any order).
  struct Counts {
    std::uint64_t omega = 0, h_max = 0, h_min = 0;
  };
  PerThread<Counts> counts;
  team_for(
      n,
      [&](std::size_t k) {
        Counts& t = counts.mine();
        const std::size_t i = active ? (*active)[k] : k;
        const double rho = solve_density(s, p, search, c, i, FloorCounts{t.omega, t.h_max, t.h_min});
        p.density[i] = rho;
        p.pressure[i] = (c.gamma - 1.0) * rho * p.internal_energy[i];
        p.sound_speed[i] = std::sqrt(c.gamma * p.pressure[i] / rho);
      },
      S::kChunk);
  counts.each([&](const Counts& t) {
    floors.omega_floor += t.omega;
    floors.h_max += t.h_max;
    floors.h_min += t.h_min;
  });
}

#define SPHDISC_DENSITY_PASS(S)                                                                          \
  template void density_pass<S>(Particles&, const typename S::Search&, const S&, const HydroConfig&, \
                                const ActiveSet*, HydroFloors&);
SPHDISC_HYDRO_SMOOTHINGS(SPHDISC_DENSITY_PASS)

}  // namespace sphdisc::hydro_detail
