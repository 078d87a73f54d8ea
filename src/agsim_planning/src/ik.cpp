#include "agsim_planning/ik.h"

#include "common.h"

#include <kdl/chainiksolverpos_lma.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <kdl/jntarray.hpp>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <vector>

namespace agsim_planning
{
using detail::contactText;
using detail::fmt;
using detail::fmtd;
using detail::now;

IkSolver::IkSolver(std::shared_ptr<const RobotModel> model, std::shared_ptr<CollisionChecker> checker)
  : model_(std::move(model)), checker_(std::move(checker))
{
  // LMA weights: position only (rotation weights 0) or the full pose
  Eigen::Matrix<double, 6, 1> pos, full;
  pos << 1.0, 1.0, 1.0, 0.0, 0.0, 0.0;
  full << 1.0, 1.0, 1.0, 1.0, 1.0, 1.0;
  position_ = std::make_unique<KDL::ChainIkSolverPos_LMA>(model_->chain(), pos, 1e-6, 300);
  pose_ = std::make_unique<KDL::ChainIkSolverPos_LMA>(model_->chain(), full, 1e-6, 300);
}

IkSolver::~IkSolver() = default;

bool IkSolver::solve(const KDL::Frame& target, bool position_only, const Config& seed, Config& out, double* err)
{
  const std::size_t n = model_->dof();
  KDL::ChainIkSolverPos_LMA& solver = *(position_only ? position_ : pose_);
  const auto& lim = model_->limits();
  Config q = seed;
  for (int round = 0; round < 4; ++round)
  {
    KDL::JntArray qi(n), qo(n);
    for (std::size_t i = 0; i < n; ++i)
      qi(i) = q[i];
    solver.CartToJnt(qi, target, qo);
    bool clamped = false;
    for (std::size_t i = 0; i < n; ++i)
    {
      double v = qo(i);
      if (!std::isfinite(v))
        return false;
      if (!lim[i].prismatic)
      {
        while (v > lim[i].upper && v - 2.0 * M_PI >= lim[i].lower - 1e-9)
          v -= 2.0 * M_PI;
        while (v < lim[i].lower && v + 2.0 * M_PI <= lim[i].upper + 1e-9)
          v += 2.0 * M_PI;
      }
      if (v > lim[i].upper || v < lim[i].lower)
      {
        if (std::fabs(v - std::min(lim[i].upper, std::max(lim[i].lower, v))) > 1e-7)
          clamped = true;
        v = std::min(lim[i].upper, std::max(lim[i].lower, v));
      }
      q[i] = v;
    }
    KDL::Frame f = model_->eeFrame(q);
    double perr = (f.p - target.p).Norm();
    double rerr = position_only ? 0.0 : KDL::diff(f.M, target.M).Norm();
    *err = perr;
    if (!clamped && perr <= tolerance_ && rerr <= 1e-3)
    {
      out = q;
      return true;
    }
    if (!clamped)
      return false;  // converged elsewhere (or not at all) inside the limits
  }
  return false;
}

Config gantryFirstSeed(const RobotModel& m, const Config& q, const Eigen::Vector3d& target)
{
  const std::size_t n = m.dof();
  KDL::ChainJntToJacSolver jac_solver(m.chain());
  KDL::JntArray qa(n);
  for (std::size_t i = 0; i < n; ++i)
    qa(i) = q[i];
  KDL::Jacobian J(n);
  jac_solver.JntToJac(qa, J);
  std::vector<int> pris;
  for (std::size_t i = 0; i < n; ++i)
    if (m.limits()[i].prismatic)
      pris.push_back(static_cast<int>(i));
  Config out = q;
  if (pris.empty())
    return out;
  Eigen::MatrixXd Jp(3, pris.size());
  for (std::size_t k = 0; k < pris.size(); ++k)
    Jp.col(k) = J.data.block<3, 1>(0, pris[k]);
  Eigen::Vector3d e = target - m.eePosition(q);
  Eigen::VectorXd d = Jp.completeOrthogonalDecomposition().solve(e);
  for (std::size_t k = 0; k < pris.size(); ++k)
  {
    const auto& l = m.limits()[pris[k]];
    out[pris[k]] = std::min(l.upper, std::max(l.lower, q[pris[k]] + d[k]));
  }
  return out;
}

IkResult IkSolver::solvePosition(const Eigen::Vector3d& position, const Config& seed, double timeout,
                                 std::mt19937& rng)
{
  IkResult r;
  const double deadline = now() + timeout;
  const std::size_t n = model_->dof();
  KDL::Frame target(KDL::Vector(position.x(), position.y(), position.z()));
  double best = std::numeric_limits<double>::infinity();
  int in_collision = 0;
  Contact last_contact;
  for (int attempt = 0; attempt < max_attempts_; ++attempt)
  {
    if (attempt > 0 && now() > deadline)
      break;
    Config s(n);
    if (attempt == 0)
      s = seed;
    else
      for (std::size_t i = 0; i < n; ++i)
        s[i] = std::uniform_real_distribution<double>(model_->limits()[i].lower, model_->limits()[i].upper)(rng);
    // alternate: plain seed, then the gantry-first variant of it
    Config s2 = gantryFirstSeed(*model_, s, position);
    for (const Config* sp : { &s2, &s })
    {
      ++r.attempts;
      Config q;
      double err = std::numeric_limits<double>::infinity();
      bool ok = solve(target, true, *sp, q, &err);
      best = std::min(best, err);
      if (!ok)
        continue;
      Contact c;
      if (checker_->inCollision(q, &c))
      {
        ++in_collision;
        last_contact = c;
        continue;
      }
      r.success = true;
      r.q = q;
      r.error = err;
      return r;
    }
  }
  r.error = best;
  std::ostringstream ss;
  ss << "no collision-free IK solution for end-effector position " << fmt(position) << " within the joint limits after "
     << r.attempts << " attempts";
  if (in_collision > 0)
    ss << " (" << in_collision << " solutions were in collision, last " << contactText(last_contact) << ")";
  else
    ss << " (unreachable: closest end-effector position " << fmtd(best, 3) << " m away)";
  r.message = ss.str();
  return r;
}

}  // namespace agsim_planning
