// Unit tests of the ROS-free core (no master): FK against the facts sheet, collision checking of the
// tank wall and the thesis start, limits, IK, planning, Cartesian path and time parameterisation.
#include "agsim_planning/planner.h"

#include <gtest/gtest.h>
#include <ompl/util/RandomNumbers.h>

#include <cmath>
#include <memory>
#include <random>

using agsim_planning::CollisionChecker;
using agsim_planning::Config;
using agsim_planning::Contact;
using agsim_planning::WorldObstacle;
using agsim_planning::PlanOptions;
using agsim_planning::Planner;
using agsim_planning::RobotModel;
using agsim_planning::ShapeType;

namespace
{
const std::string kDir = AGSIM_DESCRIPTION_DIR;
const std::vector<std::string> kJoints = { "xgantry_baselink", "ytrackplate_xgantry", "joint_s", "joint_l", "joint_e",
                                           "joint_u",          "joint_r",             "joint_b", "joint_t" };
const Config kStart = { 0.25, -0.25, 3.1415, 0.9494, 0.0, 2.3, 0.0, -1.5, 0.0 };
// found with FK: the wrist dips into the tank's wall at y = -1.275 (x 1.0, z 1.15)
const Config kInWall = { 0.2648, 0.6784, 3.1415, 0.2835, -0.0151, 0.493, -0.0013, -0.4167, 0.0 };

struct Fixture : public ::testing::Test
{
  void SetUp() override
  {
    model = RobotModel::fromUrdfFile(kDir + "/urdf/arm_gantry.urdf", "world", "xystagelink_t", kJoints);
    model->loadJointLimitsYaml(kDir + "/config/joint_limits.yaml");
    checker = std::make_shared<CollisionChecker>(model);
    checker->loadCollisionYaml(kDir + "/config/collision.yaml");
    planner = std::make_shared<Planner>(model, checker);
  }
  std::shared_ptr<RobotModel> model;
  std::shared_ptr<CollisionChecker> checker;
  std::shared_ptr<Planner> planner;
};

void expectNear(const Eigen::Vector3d& p, double x, double y, double z, double tol)
{
  EXPECT_NEAR(p.x(), x, tol);
  EXPECT_NEAR(p.y(), y, tol);
  EXPECT_NEAR(p.z(), z, tol);
}
}  // namespace

TEST_F(Fixture, ModelJointsAndLimits)
{
  ASSERT_EQ(model->dof(), 9u);
  EXPECT_EQ(model->jointNames(), kJoints);
  EXPECT_DOUBLE_EQ(model->limits()[0].lower, 0.25);
  EXPECT_DOUBLE_EQ(model->limits()[0].upper, 3.0);
  EXPECT_DOUBLE_EQ(model->limits()[0].max_acceleration, 1.0);  // joint_limits.yaml
  EXPECT_DOUBLE_EQ(model->limits()[8].max_velocity, 6.9813);
  EXPECT_TRUE(model->limits()[0].prismatic);
  EXPECT_FALSE(model->limits()[2].prismatic);
  EXPECT_TRUE(model->checkConfig(kStart, "q").empty());
  Config bad = kStart;
  bad[3] = std::nan("");
  EXPECT_NE(model->checkConfig(bad, "q").find("joint_l"), std::string::npos);
  bad[3] = 2.5;
  EXPECT_NE(model->checkConfig(bad, "q").find("outside"), std::string::npos);
  EXPECT_THROW(RobotModel::fromUrdfString("<robot", "world", "xystagelink_t"), std::runtime_error);
  EXPECT_THROW(RobotModel::fromUrdfFile(kDir + "/urdf/arm_gantry.urdf", "world", "no_link"), std::runtime_error);
}

TEST_F(Fixture, FkMatchesFactsSheet)
{
  const double tol = 1e-3;
  expectNear(model->eePosition(Config(9, 0.0)), 0.7390, -1.8957, 1.1245, tol);
  expectNear(model->eePosition(kStart), 0.9868, -2.1101, 1.5580, tol);
  Config q = kStart;
  q[0] = 1.993;
  expectNear(model->eePosition(q), 2.7298, -2.1102, 1.5580, tol);
  q[0] = 3.0;
  expectNear(model->eePosition(q), 3.7368, -2.1102, 1.5580, tol);
}

TEST_F(Fixture, TankWallInCollisionStartFree)
{
  Eigen::Vector3d p = model->eePosition(kInWall);
  // inside the wall box y [-1.300, -1.250], below its top z 1.286
  ASSERT_GT(p.y(), -1.300);
  ASSERT_LT(p.y(), -1.250);
  ASSERT_LT(p.z(), 1.286);
  Contact c;
  EXPECT_TRUE(checker->inCollision(kInWall, &c));
  EXPECT_TRUE(c.first == "tank" || c.second == "tank") << c.first << " - " << c.second;
  EXPECT_FALSE(checker->inCollision(kStart, &c)) << c.first << " - " << c.second;
  Config q = kStart;
  q[0] = 1.993;
  EXPECT_FALSE(checker->inCollision(q));
  // the world-level (broadphase + dispatcher) mode agrees
  checker->setMode(CollisionChecker::Mode::World);
  EXPECT_TRUE(checker->inCollision(kInWall));
  EXPECT_FALSE(checker->inCollision(kStart));
  checker->setMode(CollisionChecker::Mode::PairTest);
  EXPECT_NEAR(checker->minObstacleExtent(), 0.05, 1e-9);
}

TEST_F(Fixture, ObstaclesAndPadding)
{
  WorldObstacle o;
  o.name = "ball";
  o.type = ShapeType::Sphere;
  o.dims = Eigen::Vector3d(0.05, 0, 0);
  o.position = model->eePosition(kStart);
  checker->setObstacles({ o });
  EXPECT_TRUE(checker->inCollision(kStart));
  EXPECT_NEAR(checker->minObstacleExtent(), 0.05, 1e-9);
  o.position.z() += 0.3;
  checker->setObstacles({ o });
  EXPECT_FALSE(checker->inCollision(kStart));
  o.dims[0] = -1.0;
  EXPECT_THROW(checker->setObstacles({ o }), std::invalid_argument);
  checker->clearObstacles();
  EXPECT_FALSE(checker->inCollision(kStart));
  // a large padding makes the hanging wrist touch the tank (27 cm below the end effector)
  checker->setPadding(0.3);
  EXPECT_TRUE(checker->inCollision(kStart));
  checker->setPadding(0.0);
  EXPECT_THROW(checker->setAllowedPairs({ { "tank", "nope" } }), std::runtime_error);
}

TEST_F(Fixture, PositionIkAccurateAndCollisionFree)
{
  std::mt19937 rng(3);
  auto ik = planner->solvePositionIk(Eigen::Vector3d(2.73, -2.11, 1.55), kStart, 1.0, rng);
  ASSERT_TRUE(ik.success) << ik.message;
  EXPECT_LT((model->eePosition(ik.q) - Eigen::Vector3d(2.73, -2.11, 1.55)).norm(), 1e-3);
  EXPECT_TRUE(model->checkConfig(ik.q, "ik").empty());
  EXPECT_FALSE(checker->inCollision(ik.q));
  auto far = planner->solvePositionIk(Eigen::Vector3d(20.0, 0.0, 0.0), kStart, 0.3, rng);
  EXPECT_FALSE(far.success);
  EXPECT_NE(far.message.find("unreachable"), std::string::npos) << far.message;
}

TEST_F(Fixture, PlanThesisGoalDenseChecked)
{
  PlanOptions o;
  o.planning_time = 2.0;
  for (unsigned seed = 1; seed <= 5; ++seed)
  {
    o.seed = seed;
    auto r = planner->planToPosition(kStart, Eigen::Vector3d(2.73, -2.11, 1.55), o);
    ASSERT_TRUE(r.success) << r.message;
    EXPECT_TRUE(planner->checkPathDense(r.path));
    EXPECT_LT((model->eePosition(r.path.back()) - Eigen::Vector3d(2.73, -2.11, 1.55)).norm(), 1e-3);
    for (std::size_t i = 1; i < r.trajectory.size(); ++i)
      EXPECT_GT(r.trajectory.time[i], r.trajectory.time[i - 1]);
    double vr, ar;
    agsim_planning::limitRatios(r.trajectory, model->limits(), {}, &vr, &ar);
    EXPECT_LE(vr, 1.0 + 1e-6);
    EXPECT_LE(ar, 1.0 + 1e-6);
  }
}

TEST_F(Fixture, PlanAroundObstacleAndBadInput)
{
  PlanOptions o;
  o.planning_time = 5.0;
  o.seed = 11;
  Config goal = kStart;
  goal[0] = 1.993;
  // a box across the straight gantry move of the wrist
  WorldObstacle box;
  box.name = "block";
  box.dims = Eigen::Vector3d(0.1, 0.6, 0.6);
  box.position = Eigen::Vector3d(1.8, -2.11, 1.5);
  checker->setObstacles({ box });
  for (const std::string name : { "RRTConnect", "PRM" })
  {
    o.planner = name;
    auto r = planner->planToJointGoal(kStart, goal, o);
    ASSERT_TRUE(r.success) << name << ": " << r.message;
    EXPECT_TRUE(planner->checkPathDense(r.path)) << name;
    EXPECT_GT(r.path.size(), 2u) << name;  // had to go around the box
  }
  checker->clearObstacles();
  // plain RRT is slow around the box in 9-D (see make bench); RRTstar optimises until the time
  // limit; both in free space
  for (const std::string name : { "RRT", "RRTstar" })
  {
    o.planner = name;
    o.planning_time = name == "RRT" ? 2.0 : 0.3;
    auto rs = planner->planToJointGoal(kStart, goal, o);
    ASSERT_TRUE(rs.success) << name << ": " << rs.message;
    EXPECT_TRUE(planner->checkPathDense(rs.path)) << name;
  }
  o.planner = "KPIECE";
  EXPECT_NE(planner->planToJointGoal(kStart, goal, o).message.find("unknown planner"), std::string::npos);
  o.planner = "RRTConnect";
  o.planning_time = -1.0;
  EXPECT_NE(planner->planToJointGoal(kStart, goal, o).message.find("allowed_planning_time"), std::string::npos);
  o.planning_time = 1.0;
  auto r = planner->planToJointGoal(kStart, kInWall, o);
  EXPECT_FALSE(r.success);
  EXPECT_NE(r.message.find("goal configuration is in collision"), std::string::npos) << r.message;
  r = planner->planToJointGoal(kInWall, kStart, o);
  EXPECT_NE(r.message.find("start_state is in collision"), std::string::npos) << r.message;
  Config nan_goal = goal;
  nan_goal[2] = std::nan("");
  r = planner->planToJointGoal(kStart, nan_goal, o);
  EXPECT_NE(r.message.find("not finite"), std::string::npos) << r.message;
  r = planner->planToPosition(kStart, Eigen::Vector3d(std::nan(""), 0, 0), o);
  EXPECT_NE(r.message.find("not finite"), std::string::npos) << r.message;
  o.planning_time = 1e-6;
  r = planner->planToJointGoal(kStart, goal, o);
  EXPECT_FALSE(r.success);
}

TEST_F(Fixture, CartesianEllipseKeepsOrientation)
{
  // the ellipse of agsim_aico.arm.ellipse_reference (README.md): centre = start EE + (0.6, 0, 0),
  // semi-axes 0.6 (x) and 0.25 (y) in the start's horizontal plane, 100 steps, starts and ends at p0
  Eigen::Vector3d p0 = model->eePosition(kStart), c = p0 + Eigen::Vector3d(0.6, 0, 0);
  std::vector<Eigen::Vector3d> wps;
  for (int k = 1; k <= 100; ++k)
  {
    double s = k / 100.0;
    wps.push_back(c + Eigen::Vector3d(-0.6 * std::cos(2 * M_PI * s), -0.25 * std::sin(2 * M_PI * s), 0.0));
  }
  PlanOptions o;
  o.planning_time = 5.0;
  auto r = planner->planCartesianPath(kStart, wps, {}, o);
  ASSERT_TRUE(r.success) << r.message;
  EXPECT_GE(r.fraction, 0.95) << r.message;
  KDL::Rotation R0 = model->eeFrame(kStart).M;
  for (const auto& q : r.path)
  {
    EXPECT_LT(KDL::diff(R0, model->eeFrame(q).M).Norm(), 2e-3);
  }
  EXPECT_TRUE(planner->checkPathDense(r.path));
  EXPECT_LT(r.trajectory.duration(), 12.0);  // ~10 s: 1 m/s^2 on the gantry, the splines' overshoot included
  EXPECT_NEAR(r.ee_path_length, 2.785 * r.fraction, 0.02);  // ellipse perimeter ~2.785 m
}

TEST(TimeParameterization, LimitsScalingAndStrictTimes)
{
  std::vector<agsim_planning::JointLimits> lim(2);
  for (auto& l : lim)
  {
    l.name = "j";
    l.lower = -10;
    l.upper = 10;
    l.max_velocity = 1.0;
    l.max_acceleration = 2.0;
  }
  std::vector<Config> path = { { 0, 0 }, { 1, 0 }, { 1, 1 }, { 1, 1 }, { 3, -1 } };
  agsim_planning::TimingOptions o;
  for (double s : { 1.0, 0.5, 0.1 })
  {
    o.velocity_scaling = s;
    o.acceleration_scaling = s;
    auto t = agsim_planning::timeParameterize(path, lim, o);
    ASSERT_GT(t.size(), 5u);
    for (std::size_t i = 1; i < t.size(); ++i)
      ASSERT_GT(t.time[i], t.time[i - 1]);
    double vr, ar;
    agsim_planning::limitRatios(t, lim, o, &vr, &ar);
    EXPECT_LE(vr, 1.0 + 1e-6);
    EXPECT_LE(ar, 1.0 + 1e-6);
    EXPECT_GT(vr, 0.5);  // not absurdly slow
    // and what the controller executes between the points (quintic splines) is within them too
    agsim_planning::splineRatios(t, lim, o, &vr, &ar);
    EXPECT_LE(vr, 1.0 + 1e-5);
    EXPECT_LE(ar, 1.0 + 1e-5);
    for (double v : t.velocity.front())
      EXPECT_EQ(v, 0.0);
    for (double v : t.velocity.back())
      EXPECT_EQ(v, 0.0);
  }
  // a straight move: the points follow the time-optimal trapezoid D / v + v / a; the splines'
  // overshoot at its corners costs a few percent more
  o.velocity_scaling = o.acceleration_scaling = 1.0;
  auto points = agsim_planning::timeParameterizePoints({ { 0, 0 }, { 3, 1.5 } }, lim, o);
  EXPECT_NEAR(points.duration(), 3.0 / 1.0 + 1.0 / 2.0, 0.02);
  auto straight = agsim_planning::timeParameterize({ { 0, 0 }, { 3, 1.5 } }, lim, o);
  EXPECT_GE(straight.duration(), points.duration());
  EXPECT_LT(straight.duration(), 1.1 * points.duration());
  o.velocity_scaling = o.acceleration_scaling = 0.5;
  points = agsim_planning::timeParameterizePoints({ { 0, 0 }, { 3, 1.5 } }, lim, o);
  EXPECT_NEAR(points.duration(), 3.0 / 0.5 + 0.5 / 1.0, 0.04);
  straight = agsim_planning::timeParameterize({ { 0, 0 }, { 3, 1.5 } }, lim, o);
  EXPECT_LT(straight.duration(), 1.1 * points.duration());
  o.velocity_scaling = 0.0;
  EXPECT_THROW(agsim_planning::timeParameterize(path, lim, o), std::invalid_argument);
}

int main(int argc, char** argv)
{
  ompl::RNG::setSeed(1);  // repeatable planner-internal randomness (the state sampler is seeded per request)
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
