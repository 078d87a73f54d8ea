#include "agsim_planning/state_validity_checker.h"

#include "agsim_planning/state_space.h"

namespace agsim_planning
{
StateValidityChecker::StateValidityChecker(ompl::base::SpaceInformation* si, std::shared_ptr<const RobotModel> model,
                                           std::shared_ptr<CollisionChecker> checker)
  : ompl::base::StateValidityChecker(si), model_(std::move(model)), checker_(std::move(checker))
{
}

bool StateValidityChecker::isValid(const ompl::base::State* state) const
{
  return isValid(toConfig(state, model_->dof()));
}

bool StateValidityChecker::withinLimits(const Config& q) const
{
  for (std::size_t i = 0; i < q.size(); ++i)
    if (!(q[i] >= model_->limits()[i].lower - 1e-9 && q[i] <= model_->limits()[i].upper + 1e-9))
      return false;
  return true;
}

bool StateValidityChecker::isValid(const Config& q, Contact* contact) const
{
  return withinLimits(q) && !checker_->inCollision(q, contact);
}

}  // namespace agsim_planning
