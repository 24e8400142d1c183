// Exact Young–Laplace bridge between equal spheres by shooting; see young_laplace.hpp.
#include "wetpack/water/young_laplace.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <utility>

namespace wetpack::water::young_laplace {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr int kSteps = 100;    // RK4 steps over the half profile (arc length)
constexpr double kFail = 10.0; // residual of a profile that turns back or pinches

struct State {
  double x, y, psi, vol;
};

// Arc length s runs from the contact line toward the mid-plane (x decreasing).
inline State rhs(const State& s, double h) {
  const double c = std::cos(s.psi), sn = std::sin(s.psi);
  return {-c, -sn, -(c / s.y + h), kPi * s.y * s.y * c};
}

inline State axpy(const State& a, const State& k, double f) {
  return {a.x + f * k.x, a.y + f * k.y, a.psi + f * k.psi, a.vol + f * k.vol};
}

inline State rk4(const State& s, double h, double ds) {
  const State k1 = rhs(s, h);
  const State k2 = rhs(axpy(s, k1, 0.5 * ds), h);
  const State k3 = rhs(axpy(s, k2, 0.5 * ds), h);
  const State k4 = rhs(axpy(s, k3, ds), h);
  return {s.x + ds / 6 * (k1.x + 2 * k2.x + 2 * k3.x + k4.x),
          s.y + ds / 6 * (k1.y + 2 * k2.y + 2 * k3.y + k4.y),
          s.psi + ds / 6 * (k1.psi + 2 * k2.psi + 2 * k3.psi + k4.psi),
          s.vol + ds / 6 * (k1.vol + 2 * k2.vol + 2 * k3.vol + k4.vol)};
}

struct Shot {
  double residual = kFail; // ψ at the mid-plane (0 for the symmetric profile)
  State end{};
};

Shot shoot(double beta, double d, double theta, double h) {
  const double xc = 1.0 + 0.5 * d - std::cos(beta);
  State s{xc, std::sin(beta), 0.5 * kPi - beta - theta, 0.0};
  const double ds = std::min(xc, 0.5 * s.y) / kSteps;
  Shot out;
  for (int step = 0; step < 60 * kSteps; ++step) {
    if (std::cos(s.psi) <= 1e-9 || s.y <= 0.0) {
      out.residual = s.psi > 0.0 ? kFail : -kFail;
      return out;
    }
    State n = rk4(s, h, ds);
    if (n.x <= 0.0) {
      // Last partial step onto x = 0 (Newton on its length; dx/ds = −cos ψ).
      double sig = s.x / std::cos(s.psi);
      for (int it = 0; it < 4; ++it) {
        n = rk4(s, h, sig);
        sig += n.x / std::cos(n.psi);
      }
      n = rk4(s, h, sig);
      if (!(n.y > 0.0) || !std::isfinite(n.psi)) {
        out.residual = n.psi > 0.0 ? kFail : -kFail;
        return out;
      }
      out.residual = n.psi;
      out.end = n;
      return out;
    }
    // The stable family approaches the mid-plane monotonically: a profile whose ψ changes
    // sign before x = 0 has too much curvature; its residual is the crossing's distance from
    // the mid-plane (continuous with ψ(0) at the root).
    const double psi_c = 0.5 * kPi - beta - theta;
    if (psi_c != 0.0 && (n.psi > 0.0) != (psi_c > 0.0) && n.psi != 0.0) {
      const double x_cross = s.x + (n.x - s.x) * s.psi / (s.psi - n.psi);
      out.residual = psi_c > 0.0 ? -x_cross : x_cross;
      return out;
    }
    if (!(n.y > 0.0) || std::abs(n.psi) >= 0.5 * kPi || !std::isfinite(n.psi)) {
      out.residual = n.psi > 0.0 || !(n.y > 0.0) ? kFail : -kFail;
      return out;
    }
    s = n;
  }
  return out;
}

/// Brent's method on [a, b] with f(a) f(b) < 0.
template <class Fn> double brent(Fn&& f, double a, double b, double fa, double fb, double tol) {
  if (std::abs(fa) < std::abs(fb)) {
    std::swap(a, b);
    std::swap(fa, fb);
  }
  double c = a, fc = fa, dd = 0.0;
  bool bisected = true;
  for (int it = 0; it < 200 && fb != 0.0 && std::abs(b - a) > tol; ++it) {
    double s;
    if (fa != fc && fb != fc)
      s = a * fb * fc / ((fa - fb) * (fa - fc)) + b * fa * fc / ((fb - fa) * (fb - fc)) +
          c * fa * fb / ((fc - fa) * (fc - fb));
    else
      s = b - fb * (b - a) / (fb - fa);
    const double q = (3.0 * a + b) / 4.0;
    const bool outside = !((s > std::min(q, b)) && (s < std::max(q, b)));
    if (outside || (bisected && std::abs(s - b) >= 0.5 * std::abs(b - c)) ||
        (!bisected && std::abs(s - b) >= 0.5 * std::abs(c - dd)) ||
        (bisected && std::abs(b - c) < tol) || (!bisected && std::abs(c - dd) < tol)) {
      s = 0.5 * (a + b);
      bisected = true;
    } else {
      bisected = false;
    }
    const double fs = f(s);
    dd = c;
    c = b;
    fc = fb;
    if (fa * fs < 0.0) {
      b = s;
      fb = fs;
    } else {
      a = s;
      fa = fs;
    }
    if (std::abs(fa) < std::abs(fb)) {
      std::swap(a, b);
      std::swap(fa, fb);
    }
  }
  return b;
}

/// Toroidal estimate of h, the starting point of the bracket search.
double toroidal_h(double beta, double d, double theta) {
  const double phi = beta + theta;
  const double xc = 1.0 - std::cos(beta) + 0.5 * d;
  if (std::cos(phi) > 0.05) {
    const double r1 = xc / std::cos(phi);
    const double rho2 = std::sin(beta) - r1 * (1.0 - std::sin(phi));
    if (rho2 > 0.0)
      return 1.0 / r1 - 1.0 / rho2;
  }
  return -1.0 / std::sin(beta);
}

} // namespace

Profile solve_beta(double beta, double d, double theta, double h_guess) {
  Profile p;
  p.beta = beta;
  if (!(beta > 0.0) || beta >= 0.5 * kPi + 0.3)
    return p;
  auto f = [&](double h) { return shoot(beta, d, theta, h).residual; };
  double h0 = std::isfinite(h_guess) ? h_guess : toroidal_h(beta, d, theta);
  double f0 = f(h0);
  double h = h0;
  bool converged = false;
  // Secant from the guess; a failed profile falls back to the bracket search.
  if (std::abs(f0) < kFail) {
    double h1 = h0 + 1e-3 * std::max(1.0, std::abs(h0)), f1 = f(h1);
    for (int it = 0; it < 12 && std::abs(f1) < kFail; ++it) {
      if (std::abs(f1) < 1e-11 || f1 == f0) {
        converged = std::abs(f1) < 1e-9;
        h = h1;
        break;
      }
      const double h2 = h1 - f1 * (h1 - h0) / (f1 - f0);
      h0 = h1;
      f0 = f1;
      h1 = h2;
      f1 = f(h1);
    }
    if (!converged && std::abs(f1) < 1e-11) {
      converged = true;
      h = h1;
    }
  }
  if (!converged) {
    h0 = std::isfinite(h_guess) ? h_guess : toroidal_h(beta, d, theta);
    f0 = f(h0);
    double step = 0.25 * std::max(1.0, std::abs(h0));
    double h1 = h0, f1 = f0;
    bool found = false;
    for (int it = 0; it < 60; ++it) {
      h1 = f0 > 0.0 ? h0 + step : h0 - step;
      f1 = f(h1);
      if ((f0 > 0.0) != (f1 > 0.0)) {
        found = true;
        break;
      }
      h0 = h1;
      f0 = f1;
      step *= 2.0;
    }
    if (!found)
      return p;
    h = brent(f, h0, h1, f0, f1, 1e-13 * std::max(1.0, std::abs(h1)));
  }
  const Shot s = shoot(beta, d, theta, h);
  if (std::abs(s.residual) > 1e-7)
    return p;
  const double hc = 1.0 - std::cos(beta);
  p.ok = true;
  p.h = h;
  p.neck = s.end.y;
  p.V = 2.0 * (s.end.vol - kPi * hc * hc * (3.0 - hc) / 3.0);
  p.F = 2.0 * kPi * p.neck + kPi * p.neck * p.neck * h;
  return p;
}

namespace {
constexpr double kBetaLo = 1e-3, kBetaHi = 1.5, kBetaMax = 2.2;
constexpr int kScan = 20;

double volume_or_inf(double beta, double d, double theta) {
  const Profile p = solve_beta(beta, d, theta);
  return p.ok ? p.V : std::numeric_limits<double>::infinity();
}
} // namespace

Fold fold(double d, double theta) {
  Fold out;
  if (!(d > 0.0)) {
    out.ok = true;
    return out;
  }
  // Log-spaced scan of β, then golden section around the smallest volume.
  int best = -1;
  double best_V = std::numeric_limits<double>::infinity();
  double betas[kScan];
  for (int k = 0; k < kScan; ++k) {
    betas[k] = kBetaLo * std::pow(kBetaHi / kBetaLo, k / double(kScan - 1));
    const double V = volume_or_inf(betas[k], d, theta);
    if (V < best_V) {
      best_V = V;
      best = k;
    }
  }
  if (best < 0)
    return out;
  double a = betas[std::max(best - 1, 0)], b = betas[std::min(best + 1, kScan - 1)];
  const double g = 0.5 * (std::sqrt(5.0) - 1.0);
  double x1 = b - g * (b - a), x2 = a + g * (b - a);
  double f1 = volume_or_inf(x1, d, theta), f2 = volume_or_inf(x2, d, theta);
  for (int it = 0; it < 40 && b - a > 1e-7 * b; ++it) {
    if (f1 < f2) {
      b = x2;
      x2 = x1;
      f2 = f1;
      x1 = b - g * (b - a);
      f1 = volume_or_inf(x1, d, theta);
    } else {
      a = x1;
      x1 = x2;
      f1 = f2;
      x2 = a + g * (b - a);
      f2 = volume_or_inf(x2, d, theta);
    }
  }
  out.beta = f1 < f2 ? x1 : x2;
  out.V = std::min(f1, f2);
  out.ok = std::isfinite(out.V);
  return out;
}

Profile solve_volume(double v, double d, double theta, double beta_fold) {
  double lo = kBetaLo;
  if (d > 0.0 && beta_fold > 0.0) {
    lo = beta_fold;
  } else if (d > 0.0) {
    const Fold fd = fold(d, theta);
    if (!fd.ok || fd.V > v)
      return {};
    lo = fd.beta;
  }
  auto f = [&](double beta) {
    const Profile p = solve_beta(beta, d, theta);
    return p.ok ? p.V - v : 1e3;
  };
  double flo = d > 0.0 ? f(lo) : -v;
  if (d <= 0.0)
    lo = 0.0;
  double hi = std::max(lo * 1.5, 0.05), fhi = f(hi);
  while (fhi < 0.0 && hi < kBetaMax) {
    lo = hi;
    flo = fhi;
    hi = std::min(hi * 1.5, kBetaMax);
    fhi = f(hi);
  }
  if (fhi < 0.0)
    return {};
  if (flo >= 0.0)
    return solve_beta(lo, d, theta);
  const double beta = brent(f, lo, hi, flo, fhi, 1e-12);
  return solve_beta(beta, d, theta);
}

double rupture_gap(double v, double theta) {
  // V_min(d) grows with d: bisection in ln d between a gap that holds v and one that does not.
  double lo = 0.0, hi = std::max(0.05, 2.5 * std::cbrt(v));
  while (true) {
    const Fold f = fold(hi, theta);
    if (f.ok && f.V < v) {
      lo = hi;
      hi *= 2.0;
    } else {
      break;
    }
    if (hi > 50.0)
      return hi;
  }
  for (int it = 0; it < 60 && hi - lo > 1e-10 * hi; ++it) {
    const double m = lo > 0.0 ? std::sqrt(lo * hi) : 0.5 * hi;
    const Fold f = fold(m, theta);
    (f.ok && f.V < v ? lo : hi) = m;
  }
  return 0.5 * (lo + hi);
}

} // namespace wetpack::water::young_laplace
