#include "agsim_planning/time_parameterization.h"

#include <agsim_motion/quintic_segment.hpp>
#include <agsim_motion/segment_extrema.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace agsim_planning
{
namespace
{
void checkOptions(const std::vector<JointLimits>& limits, const TimingOptions& o)
{
  if (!(o.velocity_scaling > 0.0 && o.velocity_scaling <= 1.0))
    throw std::invalid_argument("max_velocity_scaling_factor must be in (0, 1]");
  if (!(o.acceleration_scaling > 0.0 && o.acceleration_scaling <= 1.0))
    throw std::invalid_argument("max_acceleration_scaling_factor must be in (0, 1]");
  if (!(o.max_step > 0.0))
    throw std::invalid_argument("max_step must be > 0");
  for (const auto& l : limits)
    if (!(l.max_velocity > 0.0) || !(l.max_acceleration > 0.0))
      throw std::invalid_argument("joint " + l.name + " needs velocity and acceleration limits > 0");
}

// finite-difference acceleration of joint j at node k (0..n) given segment durations T (n segments)
double fdAcc(const std::vector<Config>& q, const std::vector<double>& T, std::size_t k, std::size_t j)
{
  const std::size_t n = T.size();
  double w_prev = k > 0 ? (q[k][j] - q[k - 1][j]) / T[k - 1] : 0.0;
  double w_next = k < n ? (q[k + 1][j] - q[k][j]) / T[k] : 0.0;
  double dt = 0.5 * ((k > 0 ? T[k - 1] : 0.0) + (k < n ? T[k] : 0.0));
  return (w_next - w_prev) / dt;
}

// The controller's quintic of joint j on segment k (agsim_motion/quintic_segment.hpp, ros_controllers'
// quintic_spline_segment.h) matching position, velocity and acceleration at both points.
double segmentDuration(const Trajectory& traj, std::size_t k)
{
  return traj.time[k + 1] - traj.time[k];
}

void segmentCoefs(const Trajectory& traj, std::size_t k, std::size_t j, double* c)
{
  agsim_motion::segment_coefficients(agsim_motion::SegmentKind::Quintic, segmentDuration(traj, k),
                                     traj.position[k][j], traj.position[k + 1][j], traj.velocity[k][j],
                                     traj.velocity[k + 1][j], traj.acceleration[k][j], traj.acceleration[k + 1][j], c);
}

// largest distance (m or rad) by which the spline of joint j on segment k leaves [lower, upper]: its exact
// extrema (agsim_motion/segment_extrema.hpp). At rest at both points the spline is the 10-15-6 blend,
// monotone between the points, so its extrema are the points themselves.
double segmentExcess(const Trajectory& traj, const JointLimits& l, std::size_t k, std::size_t j)
{
  double lo, hi;
  if (traj.velocity[k][j] == 0.0 && traj.velocity[k + 1][j] == 0.0 && traj.acceleration[k][j] == 0.0 &&
      traj.acceleration[k + 1][j] == 0.0)
  {
    lo = std::min(traj.position[k][j], traj.position[k + 1][j]);
    hi = std::max(traj.position[k][j], traj.position[k + 1][j]);
  }
  else
  {
    double c[6];
    segmentCoefs(traj, k, j, c);
    agsim_motion::segment_extrema(c, segmentDuration(traj, k), 0, &lo, &hi);
  }
  return std::max(0.0, std::max(l.lower - lo, hi - l.upper));
}

// Where a joint's spline leaves its position range between two points (a joint resting at a limit
// while others move: its central-difference velocity at the corner is not 0), set that joint's
// velocity and acceleration at both points to 0: the spline is then the monotone 10-15-6 blend between
// two positions inside the range. Repeated until no spline leaves it (each pass only zeroes more).
void keepSplinesInRange(Trajectory& traj, const std::vector<JointLimits>& limits)
{
  for (int pass = 0; pass < 64; ++pass)
  {
    bool changed = false;
    for (std::size_t k = 0; k + 1 < traj.size(); ++k)
      for (std::size_t j = 0; j < limits.size(); ++j)
        if (segmentExcess(traj, limits[j], k, j) > 0.0)
        {
          for (std::size_t m : { k, k + 1 })
            traj.velocity[m][j] = traj.acceleration[m][j] = 0.0;
          changed = true;  // (a segment at rest at both points has no excess: each pass zeroes more)
        }
    if (!changed)
      break;
  }
}
}  // namespace

double splinePositionExcess(const Trajectory& traj, const std::vector<JointLimits>& limits)
{
  double e = 0.0;
  for (std::size_t k = 0; k + 1 < traj.size(); ++k)
    for (std::size_t j = 0; j < limits.size(); ++j)
      e = std::max(e, segmentExcess(traj, limits[j], k, j));
  return e;
}

/// Largest ratios to the (scaled) limits of the velocity and the acceleration of the quintic splines
/// that join the points (what the trajectory controller commands between them): their exact extrema.
void splineRatios(const Trajectory& traj, const std::vector<JointLimits>& limits, const TimingOptions& o,
                  double* velocity_ratio, double* acceleration_ratio)
{
  double vr = 0.0, ar = 0.0;
  for (std::size_t k = 0; k + 1 < traj.size(); ++k)
    for (std::size_t j = 0; j < limits.size(); ++j)
    {
      double c[6], lo, hi;
      segmentCoefs(traj, k, j, c);
      const double T = segmentDuration(traj, k);
      agsim_motion::segment_extrema(c, T, 1, &lo, &hi);
      vr = std::max(vr, std::max(-lo, hi) / (o.velocity_scaling * limits[j].max_velocity));
      agsim_motion::segment_extrema(c, T, 2, &lo, &hi);
      ar = std::max(ar, std::max(-lo, hi) / (o.acceleration_scaling * limits[j].max_acceleration));
    }
  *velocity_ratio = vr;
  *acceleration_ratio = ar;
}

Trajectory timeParameterize(const std::vector<Config>& path, const std::vector<JointLimits>& limits,
                            const TimingOptions& options)
{
  checkOptions(limits, options);
  // The profile below bounds the points' finite differences; the controller's quintic splines between
  // the points overshoot that near the profile's corners (up to ~30 % in acceleration), and may leave
  // the position range where a joint rests at a limit. Keep the splines in range, tighten the limits by
  // the overshoot and parameterise again until the splines themselves are within them.
  // The plan starts and ends at rest with zero acceleration: the controller's first segment from a robot
  // at rest at the first point is then the plan's own first segment. The ratios are the splines' exact
  // peaks, and a last uniform time scaling by k (velocities / k, accelerations / k^2: the same path, the
  // same position range) puts them within the limits by construction.
  TimingOptions o = options;
  Trajectory traj;
  double vr = 0.0, ar = 0.0;
  for (int iter = 0; iter < 8; ++iter)
  {
    traj = timeParameterizePoints(path, limits, o);
    if (traj.size() >= 2)
      for (std::size_t j = 0; j < limits.size(); ++j)
        traj.acceleration.front()[j] = traj.acceleration.back()[j] = 0.0;
    keepSplinesInRange(traj, limits);
    splineRatios(traj, limits, options, &vr, &ar);
    if (vr <= 1.0 && ar <= 1.0)
      return traj;
    if (vr > 1.0)
      o.velocity_scaling /= vr * 1.002;
    if (ar > 1.0)
      o.acceleration_scaling /= ar * 1.002;
  }
  const double k = std::max(std::sqrt(ar), vr) * (1.0 + 1e-9);
  for (std::size_t i = 0; i < traj.size(); ++i)
  {
    traj.time[i] *= k;
    for (std::size_t j = 0; j < limits.size(); ++j)
    {
      traj.velocity[i][j] /= k;
      traj.acceleration[i][j] /= k * k;
    }
  }
  return traj;
}

Trajectory timeParameterizePoints(const std::vector<Config>& path, const std::vector<JointLimits>& limits,
                                  const TimingOptions& options)
{
  const std::size_t dof = limits.size();
  Trajectory traj;
  if (path.empty())
    return traj;
  // 1. drop repeated points, densify
  std::vector<Config> q;
  q.push_back(path.front());
  for (std::size_t i = 1; i < path.size(); ++i)
  {
    const Config& a = q.back();
    const Config& b = path[i];
    double dmax = 0.0;
    for (std::size_t j = 0; j < dof; ++j)
      dmax = std::max(dmax, std::fabs(b[j] - a[j]));
    if (dmax < 1e-9)
      continue;
    int n = std::max(1, static_cast<int>(std::ceil(dmax / options.max_step)));
    Config a0 = a;
    for (int s = 1; s <= n; ++s)
    {
      Config c(dof);
      for (std::size_t j = 0; j < dof; ++j)
        c[j] = a0[j] + (b[j] - a0[j]) * static_cast<double>(s) / n;
      q.push_back(c);
    }
  }
  if (q.size() == 1)
  {
    // nothing to move: one point, reached at a small positive time
    traj.time.push_back(0.01);
    traj.position.push_back(q[0]);
    traj.velocity.emplace_back(dof, 0.0);
    traj.acceleration.emplace_back(dof, 0.0);
    return traj;
  }
  const std::size_t n = q.size() - 1;  // segments
  std::vector<double> L(n), vseg(n), aseg(n);
  std::vector<Config> d(n, Config(dof));
  for (std::size_t k = 0; k < n; ++k)
  {
    L[k] = RobotModel::distance(q[k], q[k + 1]);
    vseg[k] = aseg[k] = std::numeric_limits<double>::infinity();
    for (std::size_t j = 0; j < dof; ++j)
    {
      d[k][j] = (q[k + 1][j] - q[k][j]) / L[k];
      double u = std::fabs(d[k][j]);
      if (u > 1e-12)
      {
        vseg[k] = std::min(vseg[k], options.velocity_scaling * limits[j].max_velocity / u);
        aseg[k] = std::min(aseg[k], options.acceleration_scaling * limits[j].max_acceleration / u);
      }
    }
  }
  // 2. node speed limits: 0 at the ends, segment limits and the corner limit (velocity jump at a
  //    corner absorbed by the acceleration limit over the adjacent half segments)
  std::vector<double> u(n + 1, 0.0);
  for (std::size_t k = 1; k < n; ++k)
  {
    double lim = std::min(vseg[k - 1], vseg[k]);
    for (std::size_t j = 0; j < dof; ++j)
    {
      double jump = std::fabs(d[k][j] - d[k - 1][j]);
      if (jump > 1e-12)
        lim = std::min(lim, std::sqrt(options.acceleration_scaling * limits[j].max_acceleration *
                                      0.5 * (L[k - 1] + L[k]) / jump));
    }
    u[k] = lim;
  }
  // 3. forward/backward passes; where a node's finite-difference acceleration (tangential plus the
  //    corner's normal part) exceeds a limit, lower that node's speed and pass again
  std::vector<double> T(n);
  auto timing = [&]() {
    for (std::size_t k = 0; k < n; ++k)  // forward
      u[k + 1] = std::min(u[k + 1], std::sqrt(u[k] * u[k] + 2.0 * aseg[k] * L[k]));
    for (std::size_t k = n; k-- > 0;)  // backward
      u[k] = std::min(u[k], std::sqrt(u[k + 1] * u[k + 1] + 2.0 * aseg[k] * L[k]));
    for (std::size_t k = 0; k < n; ++k)
    {
      double s = u[k] + u[k + 1];
      T[k] = s > 1e-12 ? 2.0 * L[k] / s : 2.0 * std::sqrt(L[k] / aseg[k]);
      // never faster than the velocity limit on the segment
      for (std::size_t j = 0; j < dof; ++j)
        T[k] = std::max(T[k], std::fabs(q[k + 1][j] - q[k][j]) / (options.velocity_scaling * limits[j].max_velocity));
      T[k] = std::max(T[k], 1e-4);
    }
  };
  auto nodeRatio = [&](std::size_t k) {
    double ratio = 0.0;
    for (std::size_t j = 0; j < dof; ++j)
      ratio = std::max(ratio, std::fabs(fdAcc(q, T, k, j)) / (options.acceleration_scaling * limits[j].max_acceleration));
    return ratio;
  };
  timing();
  for (int iter = 0; iter < 200; ++iter)
  {
    bool changed = false;
    for (std::size_t k = 0; k <= n; ++k)
    {
      double ratio = nodeRatio(k);
      if (ratio <= 1.0 + 1e-9)
        continue;
      changed = true;
      double f = 0.97 / std::sqrt(ratio);
      if (k > 0 && k < n)
        u[k] *= f;
      if (k <= 1 && n >= 2)  // the first/last node is at rest: slow its neighbour
        u[1] = std::min(u[1], u[1] * f);
      if (k + 1 >= n && n >= 2)
        u[n - 1] = std::min(u[n - 1], u[n - 1] * f);
    }
    if (!changed)
      break;
    timing();
  }
  // 3b. guarantee: stretch the segments around any node still over a limit
  for (int iter = 0; iter < 2000; ++iter)
  {
    bool changed = false;
    for (std::size_t k = 0; k <= n; ++k)
    {
      double ratio = nodeRatio(k);
      if (ratio > 1.0 + 1e-9)
      {
        double f = std::sqrt(ratio) * (1.0 + 1e-6);
        if (k > 0)
          T[k - 1] *= f;
        if (k < n)
          T[k] *= f;
        changed = true;
      }
    }
    if (!changed)
      break;
  }
  // 4. output: times, central-difference velocities, finite-difference accelerations
  traj.time.resize(n + 1);
  traj.position = q;
  traj.velocity.assign(n + 1, Config(dof, 0.0));
  traj.acceleration.assign(n + 1, Config(dof, 0.0));
  traj.time[0] = 0.0;
  for (std::size_t k = 0; k < n; ++k)
    traj.time[k + 1] = traj.time[k] + T[k];
  for (std::size_t k = 0; k <= n; ++k)
    for (std::size_t j = 0; j < dof; ++j)
    {
      if (k > 0 && k < n)
      {
        double w0 = (q[k][j] - q[k - 1][j]) / T[k - 1];
        double w1 = (q[k + 1][j] - q[k][j]) / T[k];
        traj.velocity[k][j] = (w0 * T[k] + w1 * T[k - 1]) / (T[k - 1] + T[k]);
      }
      traj.acceleration[k][j] = fdAcc(q, T, k, j);
    }
  return traj;
}

void limitRatios(const Trajectory& traj, const std::vector<JointLimits>& limits, const TimingOptions& o,
                 double* velocity_ratio, double* acceleration_ratio)
{
  double vr = 0.0, ar = 0.0;
  const std::size_t n = traj.size();
  std::vector<double> T;
  for (std::size_t k = 0; k + 1 < n; ++k)
    T.push_back(traj.time[k + 1] - traj.time[k]);
  for (std::size_t k = 0; k + 1 < n; ++k)
    for (std::size_t j = 0; j < limits.size(); ++j)
      vr = std::max(vr, std::fabs(traj.position[k + 1][j] - traj.position[k][j]) / T[k] /
                            (o.velocity_scaling * limits[j].max_velocity));
  if (n >= 2)
    for (std::size_t k = 0; k < n; ++k)
      for (std::size_t j = 0; j < limits.size(); ++j)
        ar = std::max(ar, std::fabs(fdAcc(traj.position, T, k, j)) /
                              (o.acceleration_scaling * limits[j].max_acceleration));
  if (velocity_ratio)
    *velocity_ratio = vr;
  if (acceleration_ratio)
    *acceleration_ratio = ar;
}

}  // namespace agsim_planning
