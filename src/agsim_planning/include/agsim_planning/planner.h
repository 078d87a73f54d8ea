// ROS-free motion planning for the arm-gantry: OMPL joint-space planners (RRTConnect, RRT, RRTstar,
// PRM), position-only IK (KDL LMA with random restarts inside limits, collision-free only), Cartesian
// paths through end-effector position waypoints keeping the start orientation, dense re-check of the
// result and time parameterisation.
#ifndef AGSIM_PLANNING_PLANNER_H
#define AGSIM_PLANNING_PLANNER_H

#include "agsim_motion/collision_checker.h"
#include "agsim_motion/robot_model.h"
#include "agsim_planning/time_parameterization.h"

#include <Eigen/Core>

namespace KDL
{
class ChainIkSolverPos_LMA;
}

#include <memory>
#include <random>
#include <string>
#include <vector>

namespace agsim_planning
{
// the robot model and the collision world live in agsim_motion
using agsim_motion::CollisionChecker;
using agsim_motion::Config;
using agsim_motion::Contact;
using agsim_motion::JointLimits;
using agsim_motion::LinkGeometry;
using agsim_motion::Primitive;
using agsim_motion::RobotModel;
using agsim_motion::ShapeType;
using agsim_motion::WorldObstacle;

struct PlanOptions
{
  std::string planner = "RRTConnect";  // RRTConnect, RRT, RRTstar, PRM
  double planning_time = 5.0;          // s, the whole request (IK, planning, simplification, checks)
  bool simplify = true;
  double velocity_scaling = 1.0;
  double acceleration_scaling = 1.0;
  unsigned seed = 0;  // 0: fresh random seed; otherwise sampling and IK restarts are repeatable
};

struct CartesianOptions
{
  double eef_step = 0.01;        // m between interpolated end-effector targets
  double jump_threshold = 0.0;   // MoveIt semantics: a step longer than this x the mean step fails; 0 off
  double max_joint_step = 0.5;   // largest change of one joint between consecutive targets (m or rad)
  // each target is met within the IK tolerance (Planner::ikTolerance, 0.1 mm) and 1e-3 rad
};

struct PlanResult
{
  bool success = false;
  std::string message;
  std::vector<Config> path;  // geometric path (waypoints) that the trajectory follows
  Trajectory trajectory;
  double planning_time = 0.0;      // s, wall time of the request
  double joint_path_length = 0.0;  // sum of joint-space Euclidean segment lengths
  double ee_path_length = 0.0;     // end-effector path length (m), sampled densely
  double fraction = 0.0;           // Cartesian paths: fraction of the path achieved
  Config goal;                     // the goal configuration (IK result for position goals)
  double goal_position_error = 0.0;  // m, |FK(goal) - target| for position goals
  int ik_attempts = 0;
  std::vector<Eigen::Vector3d> ee_path;  // end-effector positions along the trajectory
};

/// Outcome of a dense check: a check that could not run (sample bound, time bound) says so and is
/// never reported as collision-free.
enum class CheckStatus
{
  Valid,
  Invalid,
  NotChecked
};

struct DenseCheck
{
  CheckStatus status = CheckStatus::NotChecked;
  std::string message;     // the reason (invalid: where; not checked: which bound)
  double resolution = 0.0;  // m, the resolution used
  double samples = 0.0;     // robot states the check needs (counted in double: no overflow)
  bool valid() const { return status == CheckStatus::Valid; }
};

struct IkResult
{
  bool success = false;
  std::string message;
  Config q;
  double error = 0.0;  // m
  int attempts = 0;
};

class Planner
{
public:
  Planner(std::shared_ptr<const RobotModel> model, std::shared_ptr<CollisionChecker> checker);

  PlanResult planToJointGoal(const Config& start, const Config& goal, const PlanOptions& options);
  PlanResult planToPosition(const Config& start, const Eigen::Vector3d& position, const PlanOptions& options);
  PlanResult planCartesianPath(const Config& start, const std::vector<Eigen::Vector3d>& waypoints,
                               const CartesianOptions& cartesian, const PlanOptions& options);

  /// Position-only IK: the seed first, then random restarts inside the limits, until a collision-free
  /// solution within tolerance or the deadline (steady clock, seconds) or max_attempts.
  IkResult solvePositionIk(const Eigen::Vector3d& position, const Config& seed, double timeout, std::mt19937& rng);

  /// Dense re-check of a polyline: every segment sampled so that no point of the robot moves more than
  /// denseResolution() between samples. On failure (or when the check cannot run) writes the reason.
  bool checkPathDense(const std::vector<Config>& path, std::string* why = nullptr, double resolution = 0.0);
  /// The same with its bounds reported: at most limits::kMaxDenseSamples states (counted before any
  /// check) and until the steady-clock deadline (s, as now()); an empty path is refused.
  DenseCheck denseCheck(const std::vector<Config>& path, double resolution, double deadline);
  /// check_trajectory: joint names + positions per point (any joint order) -> dense check, every bound
  /// checked first (point count, resolution, joints, limits), at most timeout seconds of wall time.
  DenseCheck checkTrajectory(const std::vector<std::string>& joint_names, const std::vector<Config>& points,
                             double resolution, double timeout);
  /// Half the smallest obstacle extent (tank wall thickness, extra obstacles), at most plan resolution / 2.
  double denseResolution() const;
  /// Cartesian resolution (m) of the motion checks while planning.
  void setPlanResolution(double r) { plan_resolution_ = r; }
  double planResolution() const { return plan_resolution_; }
  void setIkMaxAttempts(int n) { ik_max_attempts_ = n; }
  void setIkTolerance(double t) { ik_tolerance_ = t; }
  double ikTolerance() const { return ik_tolerance_; }

  static const std::vector<std::string>& plannerNames();
  bool motionValid(const Config& a, const Config& b, double resolution);
  bool stateValid(const Config& q, Contact* c = nullptr);

  std::shared_ptr<const RobotModel> model() const { return model_; }
  std::shared_ptr<CollisionChecker> checker() const { return checker_; }

private:
  std::string validateCommon(const Config& start, const PlanOptions& options);
  bool planJoint(const Config& start, const Config& goal, const PlanOptions& options, double deadline,
                 PlanResult& result);
  void finish(PlanResult& result, const PlanOptions& options, double t0);
  bool ikLma(const KDL::Frame& target, bool position_only, const Config& seed, Config& out, double* err);

  std::shared_ptr<const RobotModel> model_;
  std::shared_ptr<CollisionChecker> checker_;
  double plan_resolution_ = 0.05;
  int ik_max_attempts_ = 200;
  double ik_tolerance_ = 1e-4;
  std::shared_ptr<KDL::ChainIkSolverPos_LMA> ik_position_, ik_pose_;  // not thread-safe: one caller
};

}  // namespace agsim_planning
#endif
