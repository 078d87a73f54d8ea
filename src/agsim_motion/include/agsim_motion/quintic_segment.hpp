// The controller's spline segment, one joint at a time (header-only, ROS-free).
//
// As ros_controllers' joint_trajectory_controller/quintic_spline_segment.h: a segment of duration T
// joins two waypoints by the polynomial q(t) = sum_k c[k] t^k, t in [0, T], that is
//   linear  (positions only):                      c1 = (p1 - p0) / T
//   cubic   (positions and velocities):            Hermite, c2, c3 of eq. (C)
//   quintic (positions, velocities, accelerations): c3, c4, c5 of eq. (Q)
// (eq. (C): c2 = (3 (p1 - p0) - (2 v0 + v1) T) / T^2, c3 = (2 (p0 - p1) + (v0 + v1) T) / T^3;
//  eq. (Q): the unique quintic matching (p, v, a) at both ends, c0 = p0, c1 = v0, c2 = a0 / 2.)
// A segment of duration T <= 0 is its end state (c0 = p1, the rest 0).
//
// Sampling a trajectory (``sample``): the active segment is the last one starting at or before t (the
// first before any); before its start (or when it has no duration) the desired state is its start
// position at rest, after its end the end position at rest (the controller holds after the last point).
// Extrema over a segment: segment_extrema.hpp.
#ifndef AGSIM_MOTION_QUINTIC_SEGMENT_HPP
#define AGSIM_MOTION_QUINTIC_SEGMENT_HPP

#include <algorithm>
#include <cstddef>

namespace agsim_motion
{
/// Coefficients of t^0 .. t^5 of one joint's segment.
using Coefs = double[6];

/// Which end conditions a segment matches (what both of its waypoints give).
enum class SegmentKind
{
  Linear = 0,
  Cubic = 1,
  Quintic = 2
};

/// Coefficients ``c`` of the segment of duration ``T`` from (p0, v0, a0) to (p1, v1, a1); ``kind`` says
/// which of the end values are used (the others are ignored). Eqs. (C), (Q) above.
inline void segment_coefficients(SegmentKind kind, double T, double p0, double p1, double v0, double v1, double a0,
                                 double a1, double* c)
{
  std::fill(c, c + 6, 0.0);
  if (!(T > 0.0))
  {
    c[0] = p1;
    return;
  }
  c[0] = p0;
  const double T2 = T * T, T3 = T2 * T;
  if (kind == SegmentKind::Quintic)
  {
    c[1] = v0;
    c[2] = 0.5 * a0;
    c[3] = (20.0 * (p1 - p0) - (8.0 * v1 + 12.0 * v0) * T - (3.0 * a0 - a1) * T2) / (2.0 * T3);
    c[4] = (30.0 * (p0 - p1) + (14.0 * v1 + 16.0 * v0) * T + (3.0 * a0 - 2.0 * a1) * T2) / (2.0 * T3 * T);
    c[5] = (12.0 * (p1 - p0) - 6.0 * (v1 + v0) * T - (a0 - a1) * T2) / (2.0 * T3 * T2);
  }
  else if (kind == SegmentKind::Cubic)
  {
    c[1] = v0;
    c[2] = (3.0 * (p1 - p0) - (2.0 * v0 + v1) * T) / T2;
    c[3] = (2.0 * (p0 - p1) + (v0 + v1) * T) / T3;
  }
  else
  {
    c[1] = (p1 - p0) / T;
  }
}

/// Position, velocity, acceleration and jerk of coefficients ``c`` at local time s (Horner).
inline double position(const double* c, double s)
{
  return c[0] + s * (c[1] + s * (c[2] + s * (c[3] + s * (c[4] + s * c[5]))));
}
inline double velocity(const double* c, double s)
{
  return c[1] + s * (2.0 * c[2] + s * (3.0 * c[3] + s * (4.0 * c[4] + s * (5.0 * c[5]))));
}
inline double acceleration(const double* c, double s)
{
  return 2.0 * c[2] + s * (6.0 * c[3] + s * (12.0 * c[4] + s * (20.0 * c[5])));
}
inline double jerk(const double* c, double s)
{
  return 6.0 * c[3] + s * (24.0 * c[4] + s * (60.0 * c[5]));
}

/// Index of the segment active at ``t`` among ``m`` >= 1 segments with increasing ``starts``: the last
/// one starting at or before t, the first before any.
inline std::ptrdiff_t active_segment(const double* starts, std::ptrdiff_t m, double t)
{
  const std::ptrdiff_t k = std::upper_bound(starts, starts + m, t) - starts - 1;
  return k < 0 ? 0 : k;
}

/// Desired (p, v, a) of ``n`` joints at ``t`` on the segment [t0, t1] with coefficients ``c`` (n x 6, row
/// per joint) and end positions ``p1`` (n): the controller's rule (held at rest outside the span).
inline void sample_segment(double t0, double t1, const double* c, const double* p1, int n, double t, double* p,
                           double* v, double* a)
{
  if (t1 <= t0 || t < t0 || t >= t1)
  {
    const bool before = t1 <= t0 || t < t0;
    for (int j = 0; j < n; ++j)
    {
      p[j] = before ? c[6 * j] : p1[j];
      v[j] = a[j] = 0.0;
    }
    return;
  }
  const double s = t - t0;
  for (int j = 0; j < n; ++j)
  {
    const double* cj = c + 6 * j;
    p[j] = position(cj, s);
    v[j] = velocity(cj, s);
    a[j] = acceleration(cj, s);
  }
}

/// A trajectory's segments as contiguous arrays: starts, ends (m), coefficients (m x n x 6), end
/// positions (m x n). Views, not owned.
struct SegmentsView
{
  const double* starts;
  const double* ends;
  const double* coefs;
  const double* p1;
  std::ptrdiff_t m;
  int n;
};

/// Desired (p, v, a) (n each) at ``t`` of the trajectory ``tr`` (the controller's sampling rule).
inline void sample(const SegmentsView& tr, double t, double* p, double* v, double* a)
{
  const std::ptrdiff_t k = active_segment(tr.starts, tr.m, t);
  sample_segment(tr.starts[k], tr.ends[k], tr.coefs + k * tr.n * 6, tr.p1 + k * tr.n, tr.n, t, p, v, a);
}

/// Dense sampling: ``sample`` at each of the ``count`` times ``ts``; P, V, A are count x n (row-major).
inline void sample_many(const SegmentsView& tr, const double* ts, std::ptrdiff_t count, double* P, double* V,
                        double* A)
{
  for (std::ptrdiff_t i = 0; i < count; ++i)
    sample(tr, ts[i], P + i * tr.n, V + i * tr.n, A + i * tr.n);
}

}  // namespace agsim_motion
#endif
