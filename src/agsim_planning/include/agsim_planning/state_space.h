// The planning state space (OMPL's base::StateSpace concept): the arm-gantry's joints as a
// RealVectorStateSpace bounded by the model's limits, a state sampler with its own generator (a
// request's seed makes sampling repeatable; OMPL's global seed can be set only once per process), and
// the end-effector position as the default projection (as MoveIt's link() projection_evaluator; the
// KPIECE, SBL, ProjEST, STRIDE and PDST planners grid it) in place of RealVectorStateSpace's random
// linear projection, which depends on OMPL's Eigen code: in a process that loads KDL first (ours, see
// CMakeLists.txt) OMPL's default planner LBKPIECE1 on that projection found no path for a free 9-D
// straight line in 1 s, and solved it in 4 ms without KDL.
#ifndef AGSIM_PLANNING_STATE_SPACE_H
#define AGSIM_PLANNING_STATE_SPACE_H

#include "agsim_planning/motion.h"

#include <ompl/base/ProjectionEvaluator.h>
#include <ompl/base/StateSampler.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>

#include <memory>
#include <random>
#include <vector>

namespace agsim_planning
{
/// The joint values of a state of a JointStateSpace (the model's joint order).
Config toConfig(const ompl::base::State* s, std::size_t n);
/// Writes q into a state of a JointStateSpace.
void fromConfig(const Config& q, ompl::base::State* s);

/// Uniform / near / Gaussian samples inside the bounds from a generator seeded per request.
class SeededSampler : public ompl::base::StateSampler
{
public:
  SeededSampler(const ompl::base::StateSpace* space, unsigned seed);
  void sampleUniform(ompl::base::State* state) override;
  void sampleUniformNear(ompl::base::State* state, const ompl::base::State* near, double distance) override;
  void sampleGaussian(ompl::base::State* state, const ompl::base::State* mean, double stdDev) override;

private:
  std::mt19937 gen_;
  std::vector<double> lo_, hi_;
};

/// Projection onto the end-effector position (m, world frame): 3-D, cells of kCellSize.
class EndEffectorProjection : public ompl::base::ProjectionEvaluator
{
public:
  static constexpr double kCellSize = 0.1;  // m
  EndEffectorProjection(const ompl::base::StateSpace* space, std::shared_ptr<const RobotModel> model);
  unsigned int getDimension() const override { return 3; }
  void defaultCellSizes() override;
  void project(const ompl::base::State* state, Eigen::Ref<Eigen::VectorXd> projection) const override;

private:
  std::shared_ptr<const RobotModel> model_;
};

/// The model's joints, bounded by its limits (read once, at construction).
class JointStateSpace : public ompl::base::RealVectorStateSpace
{
public:
  explicit JointStateSpace(std::shared_ptr<const RobotModel> model);
  /// Every sampler allocated from now on draws from a generator seeded with `seed`.
  void setSamplerSeed(unsigned seed);
  void registerProjections() override;
  const RobotModel& model() const { return *model_; }

private:
  std::shared_ptr<const RobotModel> model_;
};

}  // namespace agsim_planning
#endif
