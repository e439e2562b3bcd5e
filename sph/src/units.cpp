#include "sphdisc/units.hpp"

#include <cmath>

namespace sphdisc {

Units Units::from_binary(double m1_msun, double m2_msun, double separation_cm, double gamma,
                         double mu, double rho0_gcc) {
  Units u;
  u.total_mass_g = (m1_msun + m2_msun) * cgs::Msun;
  u.length_cm = separation_cm;
  u.density_gcc = rho0_gcc;
  u.gamma = gamma;
  u.mean_molecular_weight = mu;
  return u;
}

double Units::separation_from_period(double m1_msun, double m2_msun, double period_s) {
  const double gm = cgs::G * (m1_msun + m2_msun) * cgs::Msun;
  const double omega = 2.0 * cgs::pi / period_s;
  return std::cbrt(gm / (omega * omega));
}

double Units::velocity_cms() const { return std::sqrt(cgs::G * total_mass_g / length_cm); }
double Units::time_s() const { return length_cm / velocity_cms(); }
double Units::period_s() const { return 2.0 * cgs::pi * time_s(); }
double Units::gas_mass_g() const { return density_gcc * length_cm * length_cm * length_cm; }
double Units::temperature_K() const {
  const double v0 = velocity_cms();
  return (gamma - 1.0) * v0 * v0 * mean_molecular_weight * cgs::m_p / cgs::k_B;
}
double Units::sound_speed(double eps) const { return std::sqrt(gamma * (gamma - 1.0) * eps); }

}  // namespace sphdisc
