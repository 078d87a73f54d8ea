// The dense motion check (OMPL's base::MotionValidator concept): a joint-space segment is sampled so
// that no point of the robot moves more than the resolution between two checked states, the bound on
// a point's motion being RobotModel::motionBound (sum_i r_i |dq_i|). A segment that needs more than
// limits::kMaxDenseSamples states cannot be checked and is never valid.
#ifndef AGSIM_PLANNING_MOTION_VALIDATOR_H
#define AGSIM_PLANNING_MOTION_VALIDATOR_H

#include "agsim_planning/state_validity_checker.h"

#include <ompl/base/MotionValidator.h>

#include <memory>
#include <utility>

namespace agsim_planning
{
class MotionValidator : public ompl::base::MotionValidator
{
public:
  /// resolution: m of Cartesian motion between checked states while planning.
  MotionValidator(ompl::base::SpaceInformation* si, std::shared_ptr<const StateValidityChecker> validity,
                  double resolution);

  /// s2 first, then the interior coarse to fine (bisection order: collisions are found early).
  bool checkMotion(const ompl::base::State* s1, const ompl::base::State* s2) const override;
  /// In order from s1; on failure `last` is the last valid state and its fraction of the segment.
  bool checkMotion(const ompl::base::State* s1, const ompl::base::State* s2,
                   std::pair<ompl::base::State*, double>& last) const override;
  /// The segment a -> b at `resolution` (m), the end point b included, the start a not.
  bool checkMotion(const Config& a, const Config& b, double resolution) const;

  void setResolution(double r) { resolution_ = r; }
  double resolution() const { return resolution_; }
  const StateValidityChecker& validity() const { return *validity_; }

  /// a + t (b - a)
  static void interpolate(const Config& a, const Config& b, double t, Config& out);

private:
  std::shared_ptr<const StateValidityChecker> validity_;
  double resolution_;
};

}  // namespace agsim_planning
#endif
