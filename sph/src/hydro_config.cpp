// The hydro configuration a scene asks for: its values, derived factors and
// the neighbour search's domain.
#include <algorithm>
#include <cmath>

#include "sphdisc/hydro.hpp"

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
  c.viscous_split = c.physical_viscosity && s.viscous_integrator == ViscousIntegrator::kRKL2;
  c.viscosity_law = s.viscosity_law;
  c.alpha_ss = s.alpha_ss;
  c.nu = s.nu;
  c.zeta_v = s.zeta_v;
  c.central_mass = s.frame == Frame::kBinary ? 1.0 / (1.0 + s.q()) : 1.0;
  c.kernel = s.kernel;
  c.courant = s.courant;
  c.viscous_factor = s.viscous_factor;
  c.limiter = s.block_steps && s.step_limiter;
  c.dissipation_rate = s.dissipation_rate;
  c.adaptive_h = s.adaptive_h;
  c.xi_factor = s.xi;
  c.h_factor = smoothing_factor(s.target_neighbours, s.dimensions);
  c.h_min = s.h_min_h * s.h;
  c.h_max = s.h_max_h * s.h;
  c.h_tolerance = s.h_tolerance;
  c.domain = scene_domain(s);
  c.list_skin = s.block_steps || s.adaptive_h ? 0.0 : s.list_skin * s.h;
  c.adaptive_list_skin = s.block_steps || !s.adaptive_h ? 0.0 : s.list_skin;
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

}  // namespace sphdisc
