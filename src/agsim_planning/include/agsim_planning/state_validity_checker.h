// The state validity checker of the joint space (OMPL's one StateValidityChecker per space): a state is
// valid when every joint is inside its limits (1e-9 slack) and the robot is collision-free in the
// checker's world (Bullet: the URDF's primitives, the tank, the rails and the extra obstacles).
#ifndef AGSIM_PLANNING_STATE_VALIDITY_CHECKER_H
#define AGSIM_PLANNING_STATE_VALIDITY_CHECKER_H

#include "agsim_planning/motion.h"

#include <ompl/base/StateValidityChecker.h>

#include <memory>

namespace agsim_planning
{
class StateValidityChecker : public ompl::base::StateValidityChecker
{
public:
  StateValidityChecker(ompl::base::SpaceInformation* si, std::shared_ptr<const RobotModel> model,
                       std::shared_ptr<CollisionChecker> checker);

  bool isValid(const ompl::base::State* state) const override;
  /// The same for a configuration; on a collision writes the contact (an empty contact: a joint limit).
  bool isValid(const Config& q, Contact* contact = nullptr) const;
  /// True if every joint is inside its limits (1e-9 slack).
  bool withinLimits(const Config& q) const;

  const RobotModel& model() const { return *model_; }
  CollisionChecker& checker() const { return *checker_; }

private:
  std::shared_ptr<const RobotModel> model_;
  std::shared_ptr<CollisionChecker> checker_;  // Bullet's world is mutable: one caller at a time
};

}  // namespace agsim_planning
#endif
