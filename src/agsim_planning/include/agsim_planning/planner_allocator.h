// The planners a request can name (OMPL picks planners through allocators, as MoveIt's
// planner_configs do): one table name -> allocator, in the order the names are listed. There is no
// fallback: a request names its planner (the node's default is RRTConnect; OMPL's own default,
// LBKPIECE1 on the random projection, is unusable next to KDL: state_space.h) and an unknown name is
// refused with the list of the known ones.
#ifndef AGSIM_PLANNING_PLANNER_ALLOCATOR_H
#define AGSIM_PLANNING_PLANNER_ALLOCATOR_H

#include <ompl/base/Planner.h>

#include <string>
#include <vector>

namespace agsim_planning
{
struct PlannerType
{
  std::string name;  // OMPL's class name
  ompl::base::PlannerAllocator allocate;
  /// the problem gets a path-length objective with an infinite cost threshold: an optimising
  /// roadmap stops at its first solution instead of using the whole planning time
  bool first_solution = false;
};

/// Every planner a request can name, in listing order (RRTConnect first: the node's default).
const std::vector<PlannerType>& plannerTypes();
/// The names of plannerTypes(), in the same order.
const std::vector<std::string>& plannerNames();
/// The entry of `name` (exact, case-sensitive), or nullptr.
const PlannerType* findPlanner(const std::string& name);
/// Empty if `name` is known, else "planner: unknown planner '<name>' (known: RRTConnect, RRT, ...)".
std::string checkPlannerName(const std::string& name);

}  // namespace agsim_planning
#endif
