#pragma once
// Analytic solutions used to set up and verify test problems.
#include <cmath>

namespace sphdisc::analytic {

// exp(-z) I_nu(z), finite for any z >= 0: the library function below z = 500
// (I_nu overflows near 700), the asymptotic series (Abramowitz & Stegun
// 9.7.1, four terms, relative error < 1e-11 there) above.
inline double scaled_bessel_i(double nu, double z) {
  if (z < 500.0) return std::cyl_bessel_i(nu, z) * std::exp(-z);
  const double mu = 4.0 * nu * nu, w = 8.0 * z;
  const double series = 1.0 - (mu - 1.0) / w + (mu - 1.0) * (mu - 9.0) / (2.0 * w * w) -
                        (mu - 1.0) * (mu - 9.0) * (mu - 25.0) / (6.0 * w * w * w);
  return series / std::sqrt(2.0 * M_PI * z);
}

// The spreading ring about a point mass 1 (G M = 1): the surface density at
// radius R of a ring of mass M let go at radius R0, with kinematic viscosity
// nu(R) = nu0 (R / R0)^n (n < 2), at tau = 12 nu0 t / R0^2. With x = R / R0,
// m = 1 - n/2 and l = 1 / (4 m), the substitution X = x^m turns the thin-disc
// diffusion equation (Pringle 1981 Eq. 2.10) for nu Sigma R^1/2 into a radial
// heat equation whose Green's function with zero torque at R = 0 gives
//   Sigma = m M / (pi R0^2) tau_m^-1 x^-(n + 1/4) exp(-(1 + x^2m)/tau_m) I_l(2 x^m / tau_m),
//   tau_m = m^2 tau,
// normalised by its t -> 0 limit (the ring). n = 0 is Lynden-Bell & Pringle
// (1974): Sigma = M / (pi R0^2) tau^-1 x^-1/4 exp(-(1 + x^2)/tau) I_1/4(2x/tau);
// n = 3/2 (the Shakura-Sunyaev law at uniform c_s, nu = alpha c_s^2 R^3/2) has l = 1.
inline double spreading_ring_sigma(double R, double tau, double R0, double M, double n = 0.0) {
  const double x = R / R0, m = 1.0 - 0.5 * n, l = 0.25 / m;
  const double tm = m * m * tau, X = std::pow(x, m);
  const double z = 2.0 * X / tm;
  // exp(-(1+X^2)/tm) I(z) = exp(-(1-X)^2/tm) [exp(-z) I(z)]: keep it finite.
  return m * M / (M_PI * R0 * R0) / tm * std::pow(x, -(n + 0.25)) * std::exp(-(1.0 - X) * (1.0 - X) / tm) *
         scaled_bessel_i(l, z);
}

}  // namespace sphdisc::analytic
