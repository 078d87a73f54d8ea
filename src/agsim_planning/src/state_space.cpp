#include "agsim_planning/state_space.h"

#include <algorithm>

namespace ob = ompl::base;

namespace agsim_planning
{
Config toConfig(const ob::State* s, std::size_t n)
{
  const auto* rv = s->as<ob::RealVectorStateSpace::StateType>();
  return Config(rv->values, rv->values + n);
}

void fromConfig(const Config& q, ob::State* s)
{
  std::copy(q.begin(), q.end(), s->as<ob::RealVectorStateSpace::StateType>()->values);
}

// ------------------------------------------------------------------------------------------ sampler
SeededSampler::SeededSampler(const ob::StateSpace* space, unsigned seed) : ob::StateSampler(space), gen_(seed)
{
  const auto* rv = space->as<ob::RealVectorStateSpace>();
  lo_ = rv->getBounds().low;
  hi_ = rv->getBounds().high;
}

void SeededSampler::sampleUniform(ob::State* state)
{
  auto* v = state->as<ob::RealVectorStateSpace::StateType>()->values;
  for (std::size_t i = 0; i < lo_.size(); ++i)
    v[i] = std::uniform_real_distribution<double>(lo_[i], hi_[i])(gen_);
}

void SeededSampler::sampleUniformNear(ob::State* state, const ob::State* near, double distance)
{
  auto* v = state->as<ob::RealVectorStateSpace::StateType>()->values;
  const auto* c = near->as<ob::RealVectorStateSpace::StateType>()->values;
  for (std::size_t i = 0; i < lo_.size(); ++i)
    v[i] = std::uniform_real_distribution<double>(std::max(lo_[i], c[i] - distance),
                                                  std::min(hi_[i], c[i] + distance))(gen_);
}

void SeededSampler::sampleGaussian(ob::State* state, const ob::State* mean, double stdDev)
{
  auto* v = state->as<ob::RealVectorStateSpace::StateType>()->values;
  const auto* c = mean->as<ob::RealVectorStateSpace::StateType>()->values;
  for (std::size_t i = 0; i < lo_.size(); ++i)
    v[i] = std::min(hi_[i], std::max(lo_[i], std::normal_distribution<double>(c[i], stdDev)(gen_)));
}

// --------------------------------------------------------------------------------------- projection
EndEffectorProjection::EndEffectorProjection(const ob::StateSpace* space, std::shared_ptr<const RobotModel> model)
  : ob::ProjectionEvaluator(space), model_(std::move(model))
{
}

void EndEffectorProjection::defaultCellSizes()
{
  cellSizes_.assign(3, kCellSize);
}

void EndEffectorProjection::project(const ob::State* state, Eigen::Ref<Eigen::VectorXd> projection) const
{
  projection = model_->eePosition(toConfig(state, model_->dof()));
}

// ------------------------------------------------------------------------------------------- space
JointStateSpace::JointStateSpace(std::shared_ptr<const RobotModel> model)
  : ob::RealVectorStateSpace(static_cast<unsigned>(model->dof())), model_(std::move(model))
{
  const std::size_t n = model_->dof();
  ob::RealVectorBounds bounds(static_cast<unsigned>(n));
  for (std::size_t i = 0; i < n; ++i)
  {
    bounds.setLow(i, model_->limits()[i].lower);
    bounds.setHigh(i, model_->limits()[i].upper);
  }
  setBounds(bounds);
  setName("agsim_joints");
}

void JointStateSpace::setSamplerSeed(unsigned seed)
{
  setStateSamplerAllocator([seed](const ob::StateSpace* s) { return std::make_shared<SeededSampler>(s, seed); });
}

void JointStateSpace::registerProjections()
{
  registerDefaultProjection(std::make_shared<EndEffectorProjection>(this, model_));
}

}  // namespace agsim_planning
