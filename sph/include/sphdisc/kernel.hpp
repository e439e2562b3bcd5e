#pragma once
// Smoothing kernels with compact support 2h (paper Sect. 2: "defined in the
// spatial range 2h"), in 1, 2 or 3 dimensions. W(r, h) = sigma_d / h^d w(r/h).
#include <cmath>
#include <string>

namespace sphdisc {

enum class KernelKind { kM4CubicSpline, kWendlandC2 };

// Each kernel's name in scenes ([sph] kernel), tables and labels: the one
// list that kernel_from_name, kernel_name and the scene key's choices read.
struct KernelNaming {
  KernelKind kind;
  const char* name;
};
inline constexpr KernelNaming kKernelNames[] = {{KernelKind::kM4CubicSpline, "m4"},
                                                {KernelKind::kWendlandC2, "wendland_c2"}};

KernelKind kernel_from_name(const std::string& name);  // InputError naming the choices if none matches
const char* kernel_name(KernelKind k);

// Monaghan & Lattanzio (1985) M4 cubic spline, the paper's baseline.
struct M4CubicSpline {
  static constexpr double kSupport = 2.0;  // in units of h
  static double sigma(int dim) {
    return dim == 1 ? 2.0 / 3.0 : dim == 2 ? 10.0 / (7.0 * M_PI) : 1.0 / M_PI;
  }
  // Both pieces evaluated and one selected: no branch, so that loops over
  // blocks of pairs vectorise.
  static double w(double q) {
    const double t = 2.0 - q;
    const double inner = 1.0 - 1.5 * q * q + 0.75 * q * q * q, outer = 0.25 * t * t * t;
    return q < 1.0 ? inner : (q < 2.0 ? outer : 0.0);
  }
  static double dw_dq(double q) {
    const double t = 2.0 - q;
    const double inner = -3.0 * q + 2.25 * q * q, outer = -0.75 * t * t;
    return q < 1.0 ? inner : (q < 2.0 ? outer : 0.0);
  }
};

// Wendland (1995) C2 with support 2h, s = q/2 (Dehnen & Aly 2012 Table 1,
// rescaled from support H to 2h). 2D/3D: (1-s)^4 (1+4s).
struct WendlandC2 {
  static constexpr double kSupport = 2.0;
  static double sigma(int dim) { return dim == 2 ? 7.0 / (4.0 * M_PI) : 21.0 / (16.0 * M_PI); }
  static double w(double q) {
    const double s = 0.5 * q, t = 1.0 - s;
    return q >= 2.0 ? 0.0 : t * t * t * t * (1.0 + 4.0 * s);
  }
  static double dw_dq(double q) {  // d/dq = (1/2) d/ds
    const double s = 0.5 * q, t = 1.0 - s;
    return q >= 2.0 ? 0.0 : -10.0 * s * t * t * t;
  }
};

// The 1-D Wendland C2 function: (1-s)^3 (1+3s).
struct WendlandC2Line {
  static constexpr double kSupport = 2.0;
  static double sigma(int) { return 5.0 / 8.0; }
  static double w(double q) {
    const double s = 0.5 * q, t = 1.0 - s;
    return q >= 2.0 ? 0.0 : t * t * t * (1.0 + 3.0 * s);
  }
  static double dw_dq(double q) {
    const double s = 0.5 * q, t = 1.0 - s;
    return q >= 2.0 ? 0.0 : -6.0 * s * t * t;
  }
};

// Runtime-dimension wrapper: W and dW/dr for a fixed h.
template <class K>
struct Kernel {
  double h, inv_h, norm, grad_norm, support_sq;
  Kernel(double h_, int dim)
      : h(h_), inv_h(1.0 / h_), norm(K::sigma(dim) / std::pow(h_, dim)),
        grad_norm(K::sigma(dim) / std::pow(h_, dim + 1)),
        support_sq(K::kSupport * K::kSupport * h_ * h_) {}
  double W(double r) const { return norm * K::w(r * inv_h); }
  // dW/dr (negative inside the support).
  double dW_dr(double r) const { return grad_norm * K::dw_dq(r * inv_h); }
};

}  // namespace sphdisc
