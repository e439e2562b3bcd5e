#pragma once
// Code units of the paper (Sect. 3) and docs/conventions.md "Units".
//   length   d12                    (binary separation)
//   speed    v0 = sqrt(G (M1+M2) / d12)
//   time     d12 / v0               (orbital period 2 pi, Omega = 1)
//   gravitating mass  M1 + M2       (so G (M1+M2) = 1)
//   gas density rho0 = 1e-9 g/cm^3  (so the gas mass unit is rho0 d12^3; the gas
//                                    does not self-gravitate, Sect. 2)
//   specific energy v0^2, temperature T0 = (gamma-1) v0^2 mu m_p / k_B.
namespace sphdisc {

namespace cgs {
inline constexpr double G = 6.67430e-8;          // cm^3 g^-1 s^-2 (CODATA 2018)
inline constexpr double Msun = 1.98847e33;       // g (IAU 2015 nominal GM / G)
inline constexpr double m_p = 1.67262192e-24;    // g
inline constexpr double k_B = 1.380649e-16;      // erg/K
inline constexpr double Rsun = 6.957e10;         // cm
inline constexpr double km = 1.0e5;              // cm
inline constexpr double day = 86400.0;           // s
inline constexpr double pi = 3.14159265358979323846;
}  // namespace cgs

struct Units {
  double total_mass_g = 0;    // M1 + M2
  double length_cm = 0;       // d12
  double density_gcc = 1e-9;  // rho0
  double gamma = 5.0 / 3.0;
  double mean_molecular_weight = 1.0;

  // Binary from its masses and separation.
  static Units from_binary(double m1_msun, double m2_msun, double separation_cm, double gamma,
                           double mu = 1.0, double rho0_gcc = 1e-9);
  // Separation from the orbital period (Kepler's third law), as observers know it.
  static double separation_from_period(double m1_msun, double m2_msun, double period_s);

  double velocity_cms() const;      // v0
  double time_s() const;            // d12 / v0
  double period_s() const;          // 2 pi d12 / v0
  double gas_mass_g() const;        // rho0 d12^3
  double temperature_K() const;     // T0 = (gamma-1) v0^2 mu m_p / k_B
  double specific_energy_cgs() const { return velocity_cms() * velocity_cms(); }

  // Thermal energy per unit mass (code units) of gas at temperature T (Eq. 4 with
  // p = rho k T / (mu m_p)): eps = k T / ((gamma-1) mu m_p) / v0^2 = T / T0.
  double internal_energy_from_temperature(double T_K) const { return T_K / temperature_K(); }
  double temperature_from_internal_energy(double eps) const { return eps * temperature_K(); }
  // Adiabatic sound speed c_s = sqrt(gamma (gamma-1) eps), code units.
  double sound_speed(double eps) const;
};

}  // namespace sphdisc
