// Time parameterisation of a joint-space polyline under per-joint velocity and acceleration limits:
// densify, time-optimal trapezoidal profile of the path speed (forward/backward passes under the
// segments' velocity/acceleration limits and a corner-speed limit), lowering the speed at any node
// whose finite-difference joint acceleration (tangential plus the corner's normal part) is over a
// limit and passing again, and finally stretching segments if any node is still over. Zero velocity
// and acceleration at both ends; strictly increasing times. The quintic splines the controller draws
// between the points (agsim_motion/quintic_segment.hpp) are checked by their exact extrema
// (agsim_motion/segment_extrema.hpp), not sampled.
#ifndef AGSIM_PLANNING_TIME_PARAMETERIZATION_H
#define AGSIM_PLANNING_TIME_PARAMETERIZATION_H

#include "agsim_motion/robot_model.h"

#include <string>
#include <vector>

namespace agsim_planning
{
using agsim_motion::Config;
using agsim_motion::JointLimits;
using agsim_motion::RobotModel;

struct Trajectory
{
  std::vector<double> time;  // s from start, strictly increasing
  std::vector<Config> position, velocity, acceleration;
  std::size_t size() const { return time.size(); }
  double duration() const { return time.empty() ? 0.0 : time.back(); }
};

struct TimingOptions
{
  double velocity_scaling = 1.0;      // (0, 1]
  double acceleration_scaling = 1.0;  // (0, 1]
  double max_step = 0.05;             // densify: largest per-joint change between points (m or rad)
};

/// Throws std::invalid_argument for bad scaling factors or limits.
Trajectory timeParameterize(const std::vector<Config>& path, const std::vector<JointLimits>& limits,
                            const TimingOptions& options);

/// One pass of the profile: within the limits at the points (finite differences), not between them.
Trajectory timeParameterizePoints(const std::vector<Config>& path, const std::vector<JointLimits>& limits,
                                  const TimingOptions& options);

/// Largest ratios to the scaled limits of the velocity and acceleration of the quintic splines between
/// the points (what the trajectory controller executes; exact extrema); timeParameterize keeps both <= 1.
void splineRatios(const Trajectory& traj, const std::vector<JointLimits>& limits, const TimingOptions& options,
                  double* velocity_ratio, double* acceleration_ratio);

/// Largest distance (m or rad) by which a quintic spline between the points leaves a joint's position
/// range [lower, upper] (exact extrema); timeParameterize keeps it 0.
double splinePositionExcess(const Trajectory& traj, const std::vector<JointLimits>& limits);

/// Largest ratio of |segment velocity| to its limit and of |finite-difference acceleration| to its
/// limit over the trajectory (<= 1 means within the scaled limits).
void limitRatios(const Trajectory& traj, const std::vector<JointLimits>& limits, const TimingOptions& options,
                 double* velocity_ratio, double* acceleration_ratio);

}  // namespace agsim_planning
#endif
