#pragma once
// Analytic solutions used to set up and verify test problems.
#include <cmath>

namespace sphdisc::analytic {

// Lynden-Bell & Pringle (1974) spreading ring, constant nu, point mass 1
// (G M = 1): the surface density of a ring of mass M initially at radius R0,
// at dimensionless time tau = 12 nu t / R0^2:
//   Sigma(x, tau) = M / (pi R0^2) tau^-1 x^-1/4 exp(-(1 + x^2)/tau) I_1/4(2x/tau),
// with x = R / R0.
inline double spreading_ring_sigma(double R, double tau, double R0, double M) {
  const double x = R / R0;
  const double z = 2.0 * x / tau;
  // exp(-(1+x^2)/tau) I(z) = exp(-(1-x)^2/tau) [exp(-z) I(z)]: keep it finite.
  const double scaled_bessel = std::cyl_bessel_i(0.25, z) * std::exp(-z);
  return M / (M_PI * R0 * R0) / tau * std::pow(x, -0.25) * std::exp(-(1.0 - x) * (1.0 - x) / tau) *
         scaled_bessel;
}

}  // namespace sphdisc::analytic
