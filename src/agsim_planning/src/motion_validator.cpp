#include "agsim_planning/motion_validator.h"

#include "agsim_planning/request_limits.h"
#include "agsim_planning/state_space.h"

#include <ompl/base/SpaceInformation.h>

#include <vector>

namespace ob = ompl::base;

namespace agsim_planning
{
MotionValidator::MotionValidator(ob::SpaceInformation* si, std::shared_ptr<const StateValidityChecker> validity,
                                 double resolution)
  : ob::MotionValidator(si), validity_(std::move(validity)), resolution_(resolution)
{
}

void MotionValidator::interpolate(const Config& a, const Config& b, double t, Config& out)
{
  out.resize(a.size());
  for (std::size_t i = 0; i < a.size(); ++i)
    out[i] = a[i] + t * (b[i] - a[i]);
}

bool MotionValidator::checkMotion(const ob::State* s1, const ob::State* s2) const
{
  const std::size_t n = si_->getStateDimension();
  if (!si_->isValid(s2))
  {
    ++invalid_;
    return false;
  }
  const bool ok = checkMotion(toConfig(s1, n), toConfig(s2, n), resolution_);
  ok ? ++valid_ : ++invalid_;
  return ok;
}

bool MotionValidator::checkMotion(const ob::State* s1, const ob::State* s2, std::pair<ob::State*, double>& last) const
{
  const std::size_t n = si_->getStateDimension();
  const Config a = toConfig(s1, n), b = toConfig(s2, n);
  const double count = sampleCount(validity_->model().motionBound(a, b), resolution_);
  if (!(count <= limits::kMaxDenseSamples))
  {
    ++invalid_;  // cannot be checked: not valid
    return false;
  }
  const std::size_t steps = static_cast<std::size_t>(count);
  Config c(n);
  for (std::size_t k = 1; k <= steps; ++k)
  {
    interpolate(a, b, static_cast<double>(k) / steps, c);
    if (!validity_->isValid(c))
    {
      const double tl = static_cast<double>(k - 1) / static_cast<double>(steps);
      if (last.first)
        si_->getStateSpace()->interpolate(s1, s2, tl, last.first);
      last.second = tl;
      ++invalid_;
      return false;
    }
  }
  ++valid_;
  return true;
}

bool MotionValidator::checkMotion(const Config& a, const Config& b, double resolution) const
{
  const double count = sampleCount(validity_->model().motionBound(a, b), resolution);
  if (!(count <= limits::kMaxDenseSamples))
    return false;  // too many samples to check: never reported as valid
  const std::size_t steps = static_cast<std::size_t>(count);
  Config c(a.size());
  // the interior in a bisection-like order (coarse first) so that collisions are found early
  std::vector<char> done(steps + 1, 0);
  for (std::size_t stride = std::size_t(1) << 22; stride >= 1; stride >>= 1)
  {
    if (stride > steps)
      continue;
    for (std::size_t k = stride; k <= steps; k += stride)
    {
      if (done[k])
        continue;
      done[k] = 1;
      interpolate(a, b, static_cast<double>(k) / steps, c);
      if (!validity_->isValid(c))
        return false;
    }
  }
  return true;
}

}  // namespace agsim_planning
