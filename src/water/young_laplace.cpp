// Exact Young–Laplace bridge between equal spheres by shooting; see young_laplace.hpp.
#include "wetpack/water/young_laplace.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <utility>
#include <vector>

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

struct UnequalShot {
  double residual = kFail;     // contact-angle mismatch at the second sphere
  State end{};                 // at the contact line on sphere 2
  double y0 = 0.0, psi0 = 0.0; // where the profile crosses x = 0
  double beta2 = 0.0;
};

// Sphere 1 (radius 1) centred at x = 1 + d/2, sphere 2 (radius rho) at x = −(rho + d/2). From
// the contact line on sphere 1 (filling angle beta1) the profile runs toward −x until it meets
// sphere 2; there its inclination must be the mirror image of the contact condition,
// ψ = −(π/2 − β2 − θ), with sin β2 = y/rho.
UnequalShot shoot_unequal(double beta1, double d, double theta, double rho, double h) {
  const double x2 = -(rho + 0.5 * d);
  const double xc = 1.0 + 0.5 * d - std::cos(beta1);
  State s{xc, std::sin(beta1), 0.5 * kPi - beta1 - theta, 0.0};
  const double ds = std::min(xc + 0.5 * d, 0.5 * s.y) / kSteps;
  auto inside2 = [&](const State& a) { return (a.x - x2) * (a.x - x2) + a.y * a.y - rho * rho; };
  UnequalShot out;
  bool crossed = false;
  double gap_min = std::numeric_limits<double>::infinity(); // to sphere 2, once past x = 0
  for (int step = 0; step < 120 * kSteps; ++step) {
    if (crossed && (s.x < x2 || std::cos(s.psi) <= 1e-9) && std::isfinite(gap_min)) {
      // Missed sphere 2 (passed over it): the residual continues the hit's contact-angle
      // mismatch through grazing (angle 0) by the miss distance, so that it changes sign
      // continuously for a glancing meniscus (small θ).
      out.residual = -theta - gap_min / rho;
      return out;
    }
    if (std::cos(s.psi) <= 1e-9 || !(s.y > 0.0) || !std::isfinite(s.psi)) {
      out.residual = s.psi > 0.0 ? kFail : -kFail;
      return out;
    }
    State n = rk4(s, h, ds);
    if (crossed)
      gap_min = std::min(gap_min, std::sqrt((n.x - x2) * (n.x - x2) + n.y * n.y) - rho);
    if (!crossed && n.x <= 0.0) {
      double sig0 = ds * s.x / (s.x - n.x); // linear share of the step to x = 0
      State at0 = rk4(s, h, sig0);
      for (int it = 0; it < 4; ++it) { // Newton on the step length (dx/ds = −cos ψ)
        sig0 += at0.x / std::cos(at0.psi);
        at0 = rk4(s, h, sig0);
      }
      out.y0 = at0.y;
      out.psi0 = at0.psi;
      crossed = true;
    }
    if (n.x < 0.0 && inside2(n) <= 0.0) {
      // Partial step onto sphere 2 (Newton on the step length of g = |p − c2|² − rho²).
      double sig = ds * inside2(s) / (inside2(s) - inside2(n));
      for (int it = 0; it < 6; ++it) {
        const State m = rk4(s, h, sig);
        const State k = rhs(m, h);
        const double dg = 2.0 * ((m.x - x2) * k.x + m.y * k.y);
        if (dg == 0.0)
          break;
        sig -= inside2(m) / dg;
      }
      n = rk4(s, h, sig);
      if (!crossed) { // d = 0 and the contact at x ≥ 0: no plane between the spheres
        out.residual = kFail;
        return out;
      }
      out.beta2 = std::asin(std::clamp(n.y / rho, -1.0, 1.0));
      if (n.x - x2 < 0.0) // beyond the sphere's equator
        out.beta2 = kPi - out.beta2;
      out.residual = n.psi + (0.5 * kPi - out.beta2 - theta);
      out.end = n;
      return out;
    }
    s = n;
  }
  return out;
}

} // namespace

Profile solve_beta_unequal(double beta1, double d, double theta, double rho, double* beta2) {
  Profile p;
  p.beta = beta1;
  if (!(beta1 > 0.0) || beta1 >= 0.5 * kPi || !(rho > 0.0))
    return p;
  auto f = [&](double h) { return shoot_unequal(beta1, d, theta, rho, h).residual; };
  // The equal-sphere suction at the reduced radius as the start of a bracket search.
  const double r_star = 2.0 * rho / (1.0 + rho);
  const Profile guess = solve_beta(beta1, d / r_star, theta);
  const double h0 = guess.ok ? guess.h / r_star : toroidal_h(beta1, d, theta);
  const double f0 = f(h0);
  double h = h0;
  if (std::abs(f0) > 1e-12) {
    // A bracket around the guess, widening from a small step: two neighbouring samples with
    // a defined residual of opposite signs (far from the root profiles turn back or pinch,
    // and the guess itself may be such a profile).
    std::vector<std::pair<double, double>> valid; // (h, residual), sorted by h
    if (std::abs(f0) < kFail)
      valid.push_back({h0, f0});
    double step = 1e-4 * std::max(1.0, std::abs(h0));
    bool found = false;
    double a = 0.0, b = 0.0, fa = 0.0, fb = 0.0;
    for (int it = 0; it < 80 && !found; ++it, step *= 1.5)
      for (double sign : {1.0, -1.0}) {
        const double hk = h0 + sign * step, fk = f(hk);
        if (!(std::abs(fk) < kFail))
          continue;
        const auto at = std::lower_bound(valid.begin(), valid.end(), std::make_pair(hk, fk));
        const auto k = valid.insert(at, {hk, fk});
        for (auto nb : {k - (k == valid.begin() ? 0 : 1), k + (k + 1 == valid.end() ? 0 : 1)})
          if (nb != k && (nb->second > 0.0) != (fk > 0.0)) {
            a = nb->first, fa = nb->second, b = hk, fb = fk;
            found = true;
          }
        if (found)
          break;
      }
    if (!found)
      return p;
    h = brent(f, a, b, fa, fb, 1e-13 * std::max(1.0, std::abs(b)));
  }
  const UnequalShot s = shoot_unequal(beta1, d, theta, rho, h);
  if (std::abs(s.residual) > 1e-7)
    return p;
  const double hc1 = 1.0 - std::cos(beta1), hc2 = rho * (1.0 - std::cos(s.beta2));
  p.ok = true;
  p.h = h;
  p.neck = s.y0;
  p.V = s.end.vol - kPi * hc1 * hc1 * (3.0 - hc1) / 3.0 - kPi * hc2 * hc2 * (3.0 * rho - hc2) / 3.0;
  p.F = 2.0 * kPi * s.y0 * std::cos(s.psi0) + kPi * s.y0 * s.y0 * h;
  if (beta2)
    *beta2 = s.beta2;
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
