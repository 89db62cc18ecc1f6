// Independent reference solutions for the transport tests, computed here from first principles
// (no code shared with core/transport beyond fresnel.h).
#pragma once

#include <cmath>
#include <vector>

namespace weft::transport_testing {

// Gauss-Legendre nodes and weights on [0, 1] (Newton on P_n, Abramowitz & Stegun 25.4.29).
inline void GaussLegendre01(int n, std::vector<double>* x, std::vector<double>* w) {
  x->resize(n);
  w->resize(n);
  for (int i = 0; i < n; ++i) {
    double z = std::cos(M_PI * (i + 0.75) / (n + 0.5)), dp = 0;
    for (int it = 0; it < 100; ++it) {
      double p0 = 1, p1 = z;
      for (int k = 2; k <= n; ++k) {
        const double p2 = ((2 * k - 1) * z * p1 - (k - 1) * p0) / k;
        p0 = p1;
        p1 = p2;
      }
      dp = n * (z * p1 - p0) / (z * z - 1);
      const double dz = p1 / dp;
      z -= dz;
      if (std::fabs(dz) < 1e-16) break;
    }
    (*x)[i] = 0.5 * (1 - z);
    (*w)[i] = 1.0 / ((1 - z * z) * dp * dp);  // 2 / ((1 - z^2) P'^2), halved for [0, 1]
  }
}

// Chandrasekhar's H-function for isotropic scattering with single-scattering albedo a, from its
// non-linear integral equation in the form (Chandrasekhar 1960, Radiative Transfer, ch. V)
//   1 / H(mu) = sqrt(1 - a) + (a / 2) int_0^1 mu' H(mu') / (mu + mu') dmu'
// solved by fixed-point iteration on Gauss-Legendre nodes.
class HFunction {
 public:
  explicit HFunction(double a, int nodes = 96) : a_(a) {
    GaussLegendre01(nodes, &x_, &w_);
    h_.assign(nodes, 1.0);
    for (int it = 0; it < 20000; ++it) {
      double change = 0;
      for (int i = 0; i < nodes; ++i) {
        const double h = Eval(x_[i]);
        change = std::fmax(change, std::fabs(h - h_[i]));
        h_[i] = h;
      }
      if (change < 1e-15) break;
    }
  }
  double operator()(double mu) const { return Eval(mu); }
  // Moments alpha_k = int_0^1 H(mu) mu^k dmu.
  double Moment(int k) const {
    double s = 0;
    for (size_t i = 0; i < x_.size(); ++i) s += w_[i] * h_[i] * std::pow(x_[i], k);
    return s;
  }

 private:
  double Eval(double mu) const {
    double s = 0;
    for (size_t i = 0; i < x_.size(); ++i) s += w_[i] * x_[i] * h_[i] / (mu + x_[i]);
    return 1.0 / (std::sqrt(1 - a_) + 0.5 * a_ * s);
  }
  double a_;
  std::vector<double> x_, w_, h_;
};

}  // namespace weft::transport_testing
