#pragma once
// Internal to the hydro passes: the smoothing policy a pass is instantiated
// with. It names the neighbour search, the kernel at a particle's h and the
// kernel gradient of a pair:
//   FixedH<K>     the paper's one h: a grid of cells 2h wide, scanned once
//                 per evaluation into neighbour lists (or, on global steps,
//                 the lists taken from candidates kept across evaluations,
//                 VerletLists), and one symmetric gradient grad_i W(r_ij, h)
//                 per pair;
//   AdaptiveH<K>  h_i per particle ("grad-h" SPH, docs/physics.md): the
//                 levels of h, the density pass's gathers kept as lists for
//                 the later passes, and the gradients at h_i and at h_j.
// Fixed h is the special case h_i = h_j = h, Omega = 1; it keeps its one
// gradient so that its sums are evaluated exactly as with a single kernel.
// The density solve of each policy is in hydro_density.cpp.
#include <cmath>
#include <cstddef>

#include "sphdisc/hydro.hpp"

namespace sphdisc::hydro_detail {

// What the passes need of particle i's own smoothing.
struct Centre {
  double h, inv_h;
};

// A pair with one h: grad_i W_ij = f r_ij.
struct SymmetricPair {
  double r, f;
  double h;   // h_i = h_j = h_ij
  double xi;  // Eq. 13's xi (absolute)
  double h_j() const { return h; }
  double h_ij() const { return h; }
  double xi_ij() const { return xi; }
};

// A pair with h_i and h_j: grad_i W(r_ij, h_i) = fi r_ij, grad_i W(r_ij, h_j) = fj r_ij.
struct GradHPair {
  double r, fi, fj;
  double hi, hj;
  double xi_factor;  // xi in units of h_ij^2
  double h_j() const { return hj; }
  // Eq. 13 with h_ij = (h_i + h_j) / 2.
  double h_ij() const { return 0.5 * (hi + hj); }
  double xi_ij() const {
    const double m = h_ij();
    return xi_factor * m * m;
  }
};

template <class K>
struct FixedH {
  using KernelType = K;
  using Search = ListedGrid;
  using Pair = SymmetricPair;
  // The particle loops' chunk (team_for): what a thread that finished its own
  // share takes from another's at a time, and the loops' end imbalance.
  static constexpr int kChunk = 64;

  Kernel<K> W;
  double xi;
  explicit FixedH(const HydroConfig& c) : W(c.h, c.dimensions), xi(c.xi) {}

  Centre centre(const Particles&, std::size_t) const { return {W.h, W.inv_h}; }
  // Every j != i inside i's support (the gather sums): from i's list where
  // the density pass recorded one, else by a scan (the same pairs in the same
  // order either way).
  template <class F>
  void gather(const Search& s, const Particles& p, std::size_t i, const Centre&, F&& f) const {
    if (s.list.has(i)) s.list.for_each(p, i, f);
    else s.grid.for_each_neighbour(p, p.x[i], p.y[i], p.z[i], i, f);
  }
  // Every j != i inside either support: with one h, the same.
  template <class F>
  void pairs(const Search& s, const Particles& p, std::size_t i, const Centre& ci, F&& f) const {
    gather(s, p, i, ci, f);
  }
  // pairs() as i's listed pairs with r2 < r2max (all of them here), then
  // beyond_list(); false where i has no list.
  bool listed(const Search& s, std::size_t i, const Centre&, NeighbourList::View& v, double& r2max) const {
    if (!s.list.has(i)) return false;
    v = s.list.view(i);
    r2max = HUGE_VAL;
    return true;
  }
  template <class F>
  void beyond_list(const Search&, const Particles&, std::size_t, const Centre&, F&&) const {}
  // m_j / rho_j grad_i W_ij / r_ij, the weight of Eq. 18.
  double weighted_gradient(double m_over_rho, double r, const Centre&) const {
    return m_over_rho * W.dW_dr(r) / r;
  }
  // p_i / (Omega_i rho_i^2): Omega = 1 with one h.
  double pressure_factor(const Particles&, std::size_t, double p_over_rho2) const { return p_over_rho2; }
  // The pair's gradient; false where it contributes nothing (r = 0). The
  // form with h_j evaluates without branches (a block of pairs at once).
  bool pair(double, const Centre&, double r2, Pair& g) const {
    g.r = std::sqrt(r2);
    g.f = W.dW_dr(g.r) / g.r;
    g.h = W.h;
    g.xi = xi;
    return r2 > 0;
  }
  bool pair(const Particles&, std::size_t, const Centre& ci, double r2, Pair& g) const {
    if (r2 <= 0) return false;
    return pair(W.h, ci, r2, g);
  }
  double h_of(const Particles&, std::size_t) const { return W.h; }
};

// W(r, h) = sigma_d / h^d w(r/h) for a per-particle h: the r derivative.
template <class K>
struct KernelOfH {
  int dim;
  double sigma;
  // h^-d = h^-1 (h^-1 or 1) (h^-1 or 1), each factor chosen by weights of 0
  // and 1 (exact, and without a branch on d that would keep a loop over
  // pairs scalar).
  double w2, u2, w3, u3;
  explicit KernelOfH(int d)
      : dim(d), sigma(K::sigma(d)), w2(d >= 2), u2(d < 2), w3(d >= 3), u3(d < 3) {}
  double inv_pow(double inv_h) const {  // h^-d, d <= 3
    return inv_h * (inv_h * w2 + u2) * (inv_h * w3 + u3);
  }
  // dW/dr / r (the factor of r_ij in grad W), zero outside the support.
  double grad_over_r(double r, double inv_h) const {
    const double q = r * inv_h;
    const double g = sigma * inv_pow(inv_h) * inv_h * K::dw_dq(q) / r;
    return ((q >= K::kSupport) | (r <= 0)) ? 0.0 : g;
  }
};

template <class K>
struct AdaptiveH {
  using KernelType = K;
  using Search = ListedLevels;
  using Pair = GradHPair;
  static constexpr int kChunk = 64;  // (team_for, as FixedH's)

  KernelOfH<K> W;
  double xi_factor;
  double eta_d;  // eta^d of h = eta (m / rho)^(1/d)
  explicit AdaptiveH(const HydroConfig& c)
      : W(c.dimensions), xi_factor(c.xi_factor), eta_d(std::pow(c.h_factor, c.dimensions)) {}

  Centre centre(const Particles& p, std::size_t i) const {
    const double h = p.smoothing_length[i];
    return {h, 1.0 / h};
  }
  // r_ij < 2 h_i: the part of the density pass's last gather for i (a wider
  // search over the same grid, so the same pairs in the same order) where
  // it recorded one, else a search.
  template <class F>
  void gather(const Search& s, const Particles& p, std::size_t i, const Centre& ci, F&& f) const {
    const double radius = K::kSupport * ci.h;
    if (s.list.has(i)) s.list.for_each_closer(p, i, radius * radius, f);
    else s.levels.gather(p, p.x[i], p.y[i], p.z[i], radius, i, f);
  }
  // r_ij < 2 max(h_i, h_j): the gather-scatter sums of the forces (the
  // gather part as in gather(), then the scatter search).
  // Keyed (global steps): i's whole list, then the pairs beyond it, each in
  // key order (the pairs outside both supports contribute nothing).
  template <class F>
  void pairs(const Search& s, const Particles& p, std::size_t i, const Centre& ci, F&& f) const {
    const double radius = K::kSupport * ci.h;
    if (!s.list.has(i)) return s.levels.pairs(p, i, radius, f);
    if (s.keyed) {
      s.list.for_each(p, i, f);
      return beyond_list(s, p, i, ci, f);
    }
    s.list.for_each_closer(p, i, radius * radius, f);
    s.levels.scatter(p, i, radius, f);
  }
  // pairs() as i's listed pairs (all within the gather's radius, which
  // exceeds 2 h_i: the pair terms keep those inside either support), then
  // beyond_list(): the scatter search for the j beyond that radius whose
  // support reaches i (none where no h_j exceeds it, as in a uniform box);
  // false where i has no list.
  bool listed(const Search& s, std::size_t i, const Centre&, NeighbourList::View& v, double& r2max) const {
    if (!s.list.has(i)) return false;
    v = s.list.view(i);
    r2max = HUGE_VAL;
    return true;
  }
  // Keyed: from i's kept candidates where the widest support is within
  // their reach, else the scatter search's pairs put in key order.
  template <class F>
  void beyond_list(const Search& s, const Particles& p, std::size_t i, const Centre&, F&& f) const {
    if (!s.keyed) return s.levels.scatter(p, i, s.list.radius(i), f);
    const double widest = s.widest * (1 + 1e-9);
    if (widest < s.list.radius(i)) return;
    if (s.kept_beyond && widest + s.slack <= s.kept->reach(i))
      return s.kept->for_each_beyond(p, i, s.list.radius(i), f);
    keyed_scatter(s.levels, p, *s.domain, i, s.list.radius(i), K::kSupport, f);
  }
  double weighted_gradient(double m_over_rho, double r, const Centre& ci) const {
    return m_over_rho * W.grad_over_r(r, ci.inv_h);
  }
  // p_i / (Omega_i rho_i^2), Omega_i from the density pass.
  double pressure_factor(const Particles& p, std::size_t i, double) const {
    return p.pressure[i] / (p.grad_h[i] * p.density[i] * p.density[i]);
  }
  // False where neither support reaches (a superset of pairs is searched).
  bool pair(double h_j, const Centre& ci, double r2, Pair& g) const {
    g.r = std::sqrt(r2);
    g.hi = ci.h;
    g.hj = h_j;
    g.fi = W.grad_over_r(g.r, ci.inv_h);
    g.fj = W.grad_over_r(g.r, 1.0 / g.hj);
    g.xi_factor = xi_factor;
    return std::abs(g.fi) + std::abs(g.fj) > 0.0;  // fi or fj non-zero, as arithmetic (vectorises)
  }
  bool pair(const Particles& p, std::size_t j, const Centre& ci, double r2, Pair& g) const {
    return pair(p.smoothing_length[j], ci, r2, g);
  }
  double h_of(const Particles& p, std::size_t j) const { return p.smoothing_length[j]; }
};

}  // namespace sphdisc::hydro_detail
