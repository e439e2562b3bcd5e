#pragma once
// Exact solution of the Riemann problem for an ideal gas (Toro 2009, ch. 4),
// used as the reference for the Sod shock tube.
#include <cmath>

namespace test {

struct State { double rho, u, p; };

class ExactRiemann {
 public:
  ExactRiemann(State L, State R, double gamma) : L_(L), R_(R), g_(gamma) {
    cL_ = std::sqrt(g_ * L.p / L.rho);
    cR_ = std::sqrt(g_ * R.p / R.rho);
    double p = 0.5 * (L.p + R.p);
    for (int i = 0; i < 100; ++i) {  // Newton on f_L(p) + f_R(p) + du = 0
      double fL, dL, fR, dR;
      f(p, L_, cL_, fL, dL);
      f(p, R_, cR_, fR, dR);
      const double dp = (fL + fR + R.u - L.u) / (dL + dR);
      p = std::max(1e-12, p - dp);
      if (std::abs(dp) < 1e-14 * p) break;
    }
    double fL, dL, fR, dR;
    f(p, L_, cL_, fL, dL);
    f(p, R_, cR_, fR, dR);
    ps_ = p;
    us_ = 0.5 * (L.u + R.u) + 0.5 * (fR - fL);
  }
  double p_star() const { return ps_; }
  double u_star() const { return us_; }

  // The solution at x / t = s.
  State sample(double s) const {
    const double g = g_;
    if (s <= us_) {  // left of the contact
      if (ps_ > L_.p) {  // left shock
        const double sh = L_.u - cL_ * std::sqrt((g + 1) / (2 * g) * ps_ / L_.p + (g - 1) / (2 * g));
        if (s < sh) return L_;
        const double r = ps_ / L_.p;
        return {L_.rho * (r + (g - 1) / (g + 1)) / ((g - 1) / (g + 1) * r + 1), us_, ps_};
      }
      const double head = L_.u - cL_;
      const double cs = cL_ * std::pow(ps_ / L_.p, (g - 1) / (2 * g));
      const double tail = us_ - cs;
      if (s < head) return L_;
      if (s > tail) return {L_.rho * std::pow(ps_ / L_.p, 1 / g), us_, ps_};
      const double u = 2 / (g + 1) * (cL_ + (g - 1) / 2 * L_.u + s);
      const double c = 2 / (g + 1) * (cL_ + (g - 1) / 2 * (L_.u - s));
      const double rho = L_.rho * std::pow(c / cL_, 2 / (g - 1));
      return {rho, u, L_.p * std::pow(c / cL_, 2 * g / (g - 1))};
    }
    if (ps_ > R_.p) {  // right shock
      const double sh = R_.u + cR_ * std::sqrt((g + 1) / (2 * g) * ps_ / R_.p + (g - 1) / (2 * g));
      if (s > sh) return R_;
      const double r = ps_ / R_.p;
      return {R_.rho * (r + (g - 1) / (g + 1)) / ((g - 1) / (g + 1) * r + 1), us_, ps_};
    }
    const double head = R_.u + cR_;
    const double cs = cR_ * std::pow(ps_ / R_.p, (g - 1) / (2 * g));
    const double tail = us_ + cs;
    if (s > head) return R_;
    if (s < tail) return {R_.rho * std::pow(ps_ / R_.p, 1 / g), us_, ps_};
    const double u = 2 / (g + 1) * (-cR_ + (g - 1) / 2 * R_.u + s);
    const double c = 2 / (g + 1) * (cR_ - (g - 1) / 2 * (R_.u - s));
    const double rho = R_.rho * std::pow(c / cR_, 2 / (g - 1));
    return {rho, u, R_.p * std::pow(c / cR_, 2 * g / (g - 1))};
  }

 private:
  void f(double p, const State& K, double c, double& val, double& der) const {
    const double g = g_;
    if (p > K.p) {
      const double A = 2 / ((g + 1) * K.rho), B = (g - 1) / (g + 1) * K.p;
      const double sq = std::sqrt(A / (p + B));
      val = (p - K.p) * sq;
      der = sq * (1 - (p - K.p) / (2 * (B + p)));
    } else {
      val = 2 * c / (g - 1) * (std::pow(p / K.p, (g - 1) / (2 * g)) - 1);
      der = 1 / (K.rho * c) * std::pow(p / K.p, -(g + 1) / (2 * g));
    }
  }
  State L_, R_;
  double g_, cL_, cR_, ps_ = 0, us_ = 0;
};

}  // namespace test
