// The velocity-gradient pass: Eq. 18 in difference form,
// V_ab = sum_j m_j (v_j - v_i)_a / rho_j dW(r_ij, h_i)/dx_b (an exact zero for
// uniform flow, docs/conventions.md), then the shear of Eq. 19 and the stress
// of Eq. 16, stored divided by rho_i^2 as Eq. 20 uses it.
#include "hydro_passes.hpp"

namespace sphdisc::hydro_detail {

template <class S>
void gradient_pass(Particles& p, const typename S::Search& search, const S& s, ViscousState& vs,
                   const HydroConfig& c, const ActiveSet* active) {
  vs.resize(p.size());
  const std::size_t n = active ? active->size() : p.size();
  auto one = [&](std::size_t k) {
    const std::size_t i = active ? (*active)[k] : k;
    const Centre ci = s.centre(p, i);
    double V[3][3] = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
    s.gather(search, p, i, ci, [&](std::size_t j, double dx, double dy, double dz, double r2) {
      if (r2 <= 0) return;  // a coincident particle: no direction, no term
      add_velocity_gradient(V, p, i, j, s.weighted_gradient(p.mass[j] / p.density[j], std::sqrt(r2), ci), dx, dy,
                            dz);
    });
    store_stress(p, vs, c, i, V);
  };
  team_for(n, one, S::kChunk);
}

#define SPHDISC_GRADIENT_PASS(S)                                                                               \
  template void gradient_pass<S>(Particles&, const typename S::Search&, const S&, ViscousState&, const HydroConfig&, \
                                 const ActiveSet*);
SPHDISC_HYDRO_SMOOTHINGS(SPHDISC_GRADIENT_PASS)

}  // namespace sphdisc::hydro_detail
