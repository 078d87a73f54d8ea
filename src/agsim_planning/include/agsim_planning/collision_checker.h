// ROS-free collision checking of the arm-gantry with Bullet's collision world: one compound shape per
// link placed by FK, static links (tank, gantry rails), run-time extra obstacles (boxes, spheres),
// allowed pairs (like an SRDF's disable_collisions) and a padding that inflates the robot's primitives.
#ifndef AGSIM_PLANNING_COLLISION_CHECKER_H
#define AGSIM_PLANNING_COLLISION_CHECKER_H

#include "agsim_planning/robot_model.h"

#include <Eigen/Geometry>

#include <memory>
#include <set>
#include <string>
#include <utility>
#include <vector>

class btCollisionObject;
class btCollisionShape;
class btCollisionWorld;
class btCollisionDispatcher;
class btBroadphaseInterface;
class btDefaultCollisionConfiguration;

namespace agsim_planning
{
struct WorldObstacle
{
  std::string name;
  ShapeType type = ShapeType::Box;  // Box (dims = sizes), Sphere (dims[0] = radius), Cylinder (radius, length; axis z)
  Eigen::Vector3d dims = Eigen::Vector3d::Zero();
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
};

struct Contact
{
  std::string first, second;
  double depth = 0.0;  // penetration depth (m, > 0)
};

class CollisionChecker
{
public:
  enum class Mode
  {
    PairTest,  // AABB pre-test of the non-allowed pairs, then btCollisionWorld::contactPairTest
    World      // btCollisionWorld::performDiscreteCollisionDetection with a pair filter (baseline)
  };

  explicit CollisionChecker(std::shared_ptr<const RobotModel> model, double padding = 0.0);
  ~CollisionChecker();
  CollisionChecker(const CollisionChecker&) = delete;
  CollisionChecker& operator=(const CollisionChecker&) = delete;

  /// Read agsim_description's collision.yaml (allowed_collisions, padding). Throws on bad content.
  void loadCollisionYaml(const std::string& path);
  void loadCollisionYamlString(const std::string& text);
  /// Names must be links with geometry (else throws, naming the link).
  void setAllowedPairs(const std::vector<std::pair<std::string, std::string>>& pairs);
  void setPadding(double padding);
  double padding() const { return padding_; }
  void setMode(Mode m) { mode_ = m; }

  /// Replace the extra obstacles; throws std::invalid_argument naming the bad field.
  void setObstacles(const std::vector<WorldObstacle>& obstacles);
  void clearObstacles() { setObstacles({}); }
  const std::vector<WorldObstacle>& obstacles() const { return obstacles_; }

  /// True if q is in collision; the first contact found is written to *contact.
  bool inCollision(const Config& q, Contact* contact = nullptr);
  /// Smallest extent of any obstacle (static links such as the tank walls, and extra obstacles).
  double minObstacleExtent() const;
  /// Number of link pairs checked (not allowed, not both static), extra obstacles included.
  std::size_t checkedPairCount() const { return pairs_.size(); }
  std::size_t checkCount() const { return checks_; }

private:
  struct Object;
  struct Filter;
  void rebuild();
  void rebuildPairs();
  bool pairTest(Contact* contact);
  bool worldTest(Contact* contact);

  std::shared_ptr<const RobotModel> model_;
  double padding_ = 0.0;
  Mode mode_ = Mode::PairTest;
  std::set<std::pair<std::string, std::string>> allowed_;
  std::vector<WorldObstacle> obstacles_;

  std::unique_ptr<btDefaultCollisionConfiguration> config_;
  std::unique_ptr<btCollisionDispatcher> dispatcher_;
  std::unique_ptr<btBroadphaseInterface> broadphase_;
  std::unique_ptr<btCollisionWorld> world_;
  std::unique_ptr<Filter> filter_;
  std::vector<std::unique_ptr<Object>> objects_;  // links first (model order), then obstacles
  std::vector<std::pair<int, int>> pairs_;
  std::vector<KDL::Frame> frames_;
  std::size_t checks_ = 0;
};

}  // namespace agsim_planning
#endif
