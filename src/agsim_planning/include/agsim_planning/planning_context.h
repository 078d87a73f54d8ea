// The planning set-up (OMPL's geometric::SimpleSetup around one space): the joint state space, its
// SpaceInformation with the state validity checker and the motion validator at the plan resolution,
// built once per planner; each request runs rounds of SimpleSetup (seeded sampler, the named planner
// from the allocator table, solve, simplify) and returns the first path that passes the dense
// re-check at the dense resolution.
#ifndef AGSIM_PLANNING_PLANNING_CONTEXT_H
#define AGSIM_PLANNING_PLANNING_CONTEXT_H

#include "agsim_planning/motion.h"
#include "agsim_planning/motion_validator.h"
#include "agsim_planning/state_space.h"
#include "agsim_planning/state_validity_checker.h"

#include <ompl/base/SpaceInformation.h>

#include <memory>
#include <string>
#include <vector>

namespace agsim_planning
{
struct PlanOptions
{
  std::string planner = "RRTConnect";  // a name of plannerNames() (planner_allocator.h)
  double planning_time = 5.0;          // s, the whole request (IK, planning, simplification, checks)
  bool simplify = true;
  double velocity_scaling = 1.0;
  double acceleration_scaling = 1.0;
  unsigned seed = 0;  // 0: fresh random seed; otherwise sampling and IK restarts are repeatable
};

class PlanningContext
{
public:
  PlanningContext(std::shared_ptr<const RobotModel> model, std::shared_ptr<CollisionChecker> checker);

  /// A joint path start -> goal (both checked valid by the caller) by o.planner within the steady-clock
  /// deadline: up to 5 rounds, each planned, simplified (<= a quarter of the planning time) and
  /// re-checked densely (simplified first, then raw; the re-check may overrun by 1 s at most).
  /// False with the reason in `why` (an unknown planner name included).
  bool solve(const Config& start, const Config& goal, const PlanOptions& o, double deadline,
             std::vector<Config>& path, std::string& why);

  /// Cartesian resolution (m) of the motion checks while planning.
  void setPlanResolution(double r) { motion_->setResolution(r); }
  double planResolution() const { return motion_->resolution(); }
  /// Half the smallest obstacle extent, at most planResolution() / 2 (dense_check.h).
  double denseResolution() const;

  const std::shared_ptr<JointStateSpace>& space() const { return space_; }
  const ompl::base::SpaceInformationPtr& spaceInformation() const { return si_; }
  const StateValidityChecker& validity() const { return *validity_; }
  const MotionValidator& motionValidator() const { return *motion_; }

private:
  std::shared_ptr<JointStateSpace> space_;
  ompl::base::SpaceInformationPtr si_;
  std::shared_ptr<StateValidityChecker> validity_;
  std::shared_ptr<MotionValidator> motion_;
};

}  // namespace agsim_planning
#endif
