// Exact extrema over a spline segment of its position, velocity, acceleration (or jerk) (header-only).
//
// The extrema of f = q^(d) over [0, T] lie at the ends or at the real roots inside of f' (eq. E1). The
// roots are isolated without dividing by a leading coefficient, so a degree drop (a cubic or a constant
// among quintics, a tiny leading term) changes nothing: in the normalised time s = t / T (s in [0, 1]) the
// roots of a polynomial g of degree <= 4 lie between consecutive roots of g' (g is monotone between them),
// found recursively down to a line; on each monotone piece whose ends differ in sign the one root is found
// by Newton's method safeguarded by bisection (eq. E2). f^(d)(t) = T^-d g^(d)(s) (eq. E3).
#ifndef AGSIM_MOTION_SEGMENT_EXTREMA_HPP
#define AGSIM_MOTION_SEGMENT_EXTREMA_HPP

#include <algorithm>
#include <cmath>
#include <utility>

namespace agsim_motion
{
namespace detail
{
inline double horner(const double* g, int deg, double s)
{
  double r = g[deg];
  for (int k = deg - 1; k >= 0; --k)
    r = r * s + g[k];
  return r;
}

/// The one root in (lo, hi) of g (degree deg), monotone there, with g(lo) = glo and g(hi) = ghi of opposite
/// signs (eq. E2: from the secant point, Newton steps kept inside the bracket, else bisection; a step below
/// 1e-10 ends it, the root then good to ~1e-20 where g' is not small).
inline double bracketed_root(const double* g, const double* dg, int deg, double lo, double hi, double glo, double ghi)
{
  double x = lo - glo * (hi - lo) / (ghi - glo);
  if (!(x > lo && x < hi))
    x = 0.5 * (lo + hi);
  for (int it = 0; it < 100; ++it)
  {
    const double gx = horner(g, deg, x);
    if (gx == 0.0)
      return x;
    if ((gx < 0.0) == (glo < 0.0))
      lo = x;
    else
      hi = x;
    const double d = horner(dg, deg - 1, x);
    double nx = d != 0.0 ? x - gx / d : lo - 1.0;
    if (!(nx > lo && nx < hi))
      nx = 0.5 * (lo + hi);
    if (std::fabs(nx - x) <= 1e-10)
      return nx;
    x = nx;
  }
  return x;
}

/// Sign-changing real roots in (0, 1) of g0 + g1 s + g2 s^2 (the stable closed form; a tiny g2 only moves
/// a root far outside), ascending; returns their count.
inline int quadratic_roots_in_unit(const double* g, double* roots)
{
  const double a = g[2], b = g[1], c = g[0];
  if (a == 0.0)
  {
    if (b == 0.0)
      return 0;
    const double r = -c / b;
    roots[0] = r;
    return r > 0.0 && r < 1.0 ? 1 : 0;
  }
  const double disc = b * b - 4.0 * a * c;
  if (!(disc > 0.0))
    return 0;  // no real root, or a double one (no sign change)
  const double q = -0.5 * (b + std::copysign(std::sqrt(disc), b));
  double r1 = q / a, r2 = q != 0.0 ? c / q : -r1;
  if (r1 > r2)
    std::swap(r1, r2);
  int count = 0;
  for (double r : { r1, r2 })
    if (r > 0.0 && r < 1.0)
      roots[count++] = r;
  return count;
}

/// Sign-changing real roots in (0, 1) of g (degree deg <= 4, coefficients of s^k), ascending; returns
/// their count (<= deg). Eq. E1's recursion: the roots of g' split [0, 1] into pieces where g is monotone;
/// a quadratic's roots are its closed form.
inline int roots_in_unit(const double* g, int deg, double* roots)
{
  if (deg <= 0)
    return 0;
  if (deg <= 2)
  {
    const double q[3] = { g[0], g[1], deg == 2 ? g[2] : 0.0 };
    return quadratic_roots_in_unit(q, roots);
  }
  double dg[4];
  for (int k = 1; k <= deg; ++k)
    dg[k - 1] = k * g[k];
  double crit[6];
  crit[0] = 0.0;
  const int nc = roots_in_unit(dg, deg - 1, crit + 1);
  crit[nc + 1] = 1.0;
  int count = 0;
  double ga = horner(g, deg, 0.0);
  for (int i = 0; i <= nc; ++i)
  {
    const double a = crit[i], b = crit[i + 1];
    const double gb = horner(g, deg, b);
    if ((ga < 0.0 && gb > 0.0) || (ga > 0.0 && gb < 0.0))
      roots[count++] = bracketed_root(g, dg, deg, a, b, ga, gb);
    ga = gb;
  }
  return count;
}
}  // namespace detail

/// Exact (min, max) over t in [0, T] of the ``derivative``-th derivative (0 position, 1 velocity,
/// 2 acceleration, 3 jerk) of the polynomial with coefficients ``c`` (t^0 .. t^5). A segment of
/// duration T <= 0 is its end state: position c[0], higher derivatives 0.
inline void segment_extrema(const double* c, double T, int derivative, double* lo, double* hi)
{
  if (!(T > 0.0))
  {
    *lo = *hi = derivative == 0 ? c[0] : 0.0;
    return;
  }
  // coefficients in s = t / T, differentiated ``derivative`` times (in s)
  double g[6];
  double Tk = 1.0;
  for (int k = 0; k < 6; ++k, Tk *= T)
    g[k] = c[k] * Tk;
  int deg = 5;
  for (int d = 0; d < derivative && deg >= 0; ++d, --deg)
    for (int k = 1; k <= deg; ++k)
      g[k - 1] = k * g[k];
  if (deg < 0)
  {
    *lo = *hi = 0.0;
    return;
  }
  const double scale = std::pow(T, -derivative);  // eq. E3
  double dg[5];
  for (int k = 1; k <= deg; ++k)
    dg[k - 1] = k * g[k];
  double r[4];
  const int nr = detail::roots_in_unit(dg, deg - 1, r);
  double mn = detail::horner(g, deg, 0.0), mx = mn;
  const double e = detail::horner(g, deg, 1.0);
  mn = std::min(mn, e);
  mx = std::max(mx, e);
  for (int i = 0; i < nr; ++i)
  {
    const double x = detail::horner(g, deg, r[i]);
    mn = std::min(mn, x);
    mx = std::max(mx, x);
  }
  *lo = mn * scale;
  *hi = mx * scale;
}

}  // namespace agsim_motion
#endif
