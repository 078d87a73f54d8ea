#include "agsim_planning/collision_checker.h"

#include "agsim_planning/request_limits.h"

#include <btBulletCollisionCommon.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace agsim_planning
{
namespace
{
// Bullet's convex margin is inside the box/cylinder dimensions; keep it small (but below any half
// extent, e.g. the 0.025 m half thickness of the tank walls) so corners are nearly sharp.
constexpr double kMargin = 0.002;

btTransform toBt(const KDL::Frame& f)
{
  const KDL::Rotation& M = f.M;
  return btTransform(btMatrix3x3(M(0, 0), M(0, 1), M(0, 2), M(1, 0), M(1, 1), M(1, 2), M(2, 0), M(2, 1), M(2, 2)),
                     btVector3(f.p.x(), f.p.y(), f.p.z()));
}

std::unique_ptr<btCollisionShape> makeShape(ShapeType type, const Eigen::Vector3d& dims, double pad)
{
  std::unique_ptr<btCollisionShape> s;
  switch (type)
  {
    case ShapeType::Box:
      s.reset(new btBoxShape(btVector3(0.5 * dims[0] + pad, 0.5 * dims[1] + pad, 0.5 * dims[2] + pad)));
      break;
    case ShapeType::Cylinder:
      s.reset(new btCylinderShapeZ(btVector3(dims[0] + pad, dims[0] + pad, 0.5 * dims[1] + pad)));
      break;
    case ShapeType::Sphere:
      return std::unique_ptr<btCollisionShape>(new btSphereShape(dims[0] + pad));
  }
  double half_min = 0.5 * dims.head(type == ShapeType::Box ? 3 : 2).minCoeff() + pad;
  s->setMargin(std::min(kMargin, 0.5 * half_min));
  return s;
}

struct PenetrationCallback : public btCollisionWorld::ContactResultCallback
{
  double depth = 0.0;
  bool hit = false;
  btScalar addSingleResult(btManifoldPoint& cp, const btCollisionObjectWrapper*, int, int,
                           const btCollisionObjectWrapper*, int, int) override
  {
    if (cp.getDistance() < 0)
    {
      hit = true;
      depth = std::max(depth, -static_cast<double>(cp.getDistance()));
    }
    return 0;
  }
};

struct PairFilter : public btOverlapFilterCallback
{
  const std::vector<std::vector<char>>* check = nullptr;
  bool needBroadphaseCollision(btBroadphaseProxy* a, btBroadphaseProxy* b) const override
  {
    auto* oa = static_cast<btCollisionObject*>(a->m_clientObject);
    auto* ob = static_cast<btCollisionObject*>(b->m_clientObject);
    std::size_t i = static_cast<std::size_t>(oa->getUserIndex()), j = static_cast<std::size_t>(ob->getUserIndex());
    return check && i < check->size() && j < check->size() && (*check)[i][j] != 0;
  }
};

std::pair<std::string, std::string> ordered(const std::string& a, const std::string& b)
{
  return a < b ? std::make_pair(a, b) : std::make_pair(b, a);
}
}  // namespace

struct CollisionChecker::Object
{
  std::string name;
  int link = -1;  // index into model links, -1 for an obstacle
  bool movable = false;
  std::vector<std::unique_ptr<btCollisionShape>> children;
  std::unique_ptr<btCompoundShape> compound;
  std::unique_ptr<btCollisionObject> object;
  btVector3 aabb_min, aabb_max;
};

struct CollisionChecker::Filter
{
  PairFilter filter;
  std::vector<std::vector<char>> check;
};

CollisionChecker::CollisionChecker(std::shared_ptr<const RobotModel> model, double padding)
  : model_(std::move(model)), padding_(padding)
{
  if (!std::isfinite(padding_) || padding_ < 0.0)
    throw std::invalid_argument("padding must be finite and >= 0");
  config_.reset(new btDefaultCollisionConfiguration());
  dispatcher_.reset(new btCollisionDispatcher(config_.get()));
  broadphase_.reset(new btDbvtBroadphase());
  world_.reset(new btCollisionWorld(dispatcher_.get(), broadphase_.get(), config_.get()));
  filter_.reset(new Filter());
  world_->getPairCache()->setOverlapFilterCallback(&filter_->filter);
  rebuild();
}

CollisionChecker::~CollisionChecker()
{
  for (auto& o : objects_)
    world_->removeCollisionObject(o->object.get());
  objects_.clear();
  world_.reset();
}

void CollisionChecker::loadCollisionYaml(const std::string& path)
{
  std::ifstream in(path);
  if (!in)
    throw std::runtime_error("cannot read collision file '" + path + "'");
  std::stringstream ss;
  ss << in.rdbuf();
  loadCollisionYamlString(ss.str());
}

void CollisionChecker::loadCollisionYamlString(const std::string& text)
{
  YAML::Node root;
  try
  {
    root = YAML::Load(text);
  }
  catch (const YAML::Exception& e)
  {
    throw std::runtime_error(std::string("collision YAML: ") + e.what());
  }
  std::vector<std::pair<std::string, std::string>> pairs;
  YAML::Node ac = root["allowed_collisions"];
  if (ac)
  {
    if (!ac.IsSequence())
      throw std::runtime_error("collision YAML: allowed_collisions must be a list of [linkA, linkB, reason]");
    for (std::size_t i = 0; i < ac.size(); ++i)
    {
      if (!ac[i].IsSequence() || ac[i].size() < 2)
        throw std::runtime_error("collision YAML: allowed_collisions[" + std::to_string(i) +
                                 "] must be [linkA, linkB, reason]");
      pairs.emplace_back(ac[i][0].as<std::string>(), ac[i][1].as<std::string>());
    }
  }
  setAllowedPairs(pairs);
  if (root["padding"])
    setPadding(root["padding"].as<double>());
}

void CollisionChecker::setAllowedPairs(const std::vector<std::pair<std::string, std::string>>& pairs)
{
  std::set<std::string> names;
  for (const auto& l : model_->links())
    names.insert(l.name);
  std::set<std::pair<std::string, std::string>> allowed;
  for (const auto& p : pairs)
  {
    for (const auto& n : {p.first, p.second})
      if (!names.count(n))
        throw std::runtime_error("allowed collision pair names link '" + n + "', which has no collision geometry");
    allowed.insert(ordered(p.first, p.second));
  }
  allowed_ = allowed;
  rebuildPairs();
}

void CollisionChecker::setPadding(double padding)
{
  if (!std::isfinite(padding) || padding < 0.0)
    throw std::invalid_argument("padding must be finite and >= 0 (got " + std::to_string(padding) + ")");
  padding_ = padding;
  rebuild();
}

void CollisionChecker::setObstacles(const std::vector<WorldObstacle>& obstacles)
{
  const std::string bound = checkObstacles(obstacles);  // request_limits.h: count, sizes, poses
  if (!bound.empty())
    throw std::invalid_argument(bound);
  std::set<std::string> names;
  for (const auto& l : model_->links())
    names.insert(l.name);
  for (std::size_t i = 0; i < obstacles.size(); ++i)
  {
    const WorldObstacle& o = obstacles[i];
    std::string w = "obstacles[" + std::to_string(i) + "]";
    if (o.name.empty())
      throw std::invalid_argument(w + ".name is empty");
    if (names.count(o.name))
      throw std::invalid_argument(w + ".name '" + o.name + "' is used twice or by a link");
    names.insert(o.name);
    int n = o.type == ShapeType::Box ? 3 : (o.type == ShapeType::Sphere ? 1 : 2);  // Cylinder: radius, length
    for (int k = 0; k < n; ++k)
      if (!std::isfinite(o.dims[k]) || o.dims[k] <= 0.0)
        throw std::invalid_argument(w + ".dimensions must be finite and > 0");
    if (!o.position.allFinite() || !o.orientation.coeffs().allFinite())
      throw std::invalid_argument(w + ".pose is not finite");
    if (std::fabs(o.orientation.norm() - 1.0) > 1e-3)
      throw std::invalid_argument(w + ".pose.orientation is not a unit quaternion");
  }
  obstacles_ = obstacles;
  for (auto& o : obstacles_)
    o.orientation.normalize();
  rebuild();
}

void CollisionChecker::rebuild()
{
  for (auto& o : objects_)
    world_->removeCollisionObject(o->object.get());
  objects_.clear();
  const auto& links = model_->links();
  auto add = [this](std::unique_ptr<Object> obj, bool movable) {
    obj->movable = movable;
    obj->object.reset(new btCollisionObject());
    obj->object->setCollisionShape(obj->compound.get());
    obj->object->setUserIndex(static_cast<int>(objects_.size()));
    if (!movable)
      obj->object->setCollisionFlags(btCollisionObject::CF_STATIC_OBJECT);
    objects_.push_back(std::move(obj));
  };
  for (std::size_t i = 0; i < links.size(); ++i)
  {
    std::unique_ptr<Object> obj(new Object());
    obj->name = links[i].name;
    obj->link = static_cast<int>(i);
    obj->compound.reset(new btCompoundShape(links[i].shapes.size() > 1));
    for (const auto& p : links[i].shapes)
    {
      obj->children.push_back(makeShape(p.type, p.dims, links[i].movable ? padding_ : 0.0));
      obj->compound->addChildShape(toBt(p.origin), obj->children.back().get());
    }
    bool movable = links[i].movable;
    add(std::move(obj), movable);
    if (!movable)
      objects_.back()->object->setWorldTransform(toBt(links[i].static_pose));
  }
  for (const auto& o : obstacles_)
  {
    std::unique_ptr<Object> obj(new Object());
    obj->name = o.name;
    obj->compound.reset(new btCompoundShape(false));
    obj->children.push_back(makeShape(o.type, o.dims, 0.0));
    obj->compound->addChildShape(btTransform::getIdentity(), obj->children.back().get());
    add(std::move(obj), false);
    btTransform t(btQuaternion(o.orientation.x(), o.orientation.y(), o.orientation.z(), o.orientation.w()),
                  btVector3(o.position.x(), o.position.y(), o.position.z()));
    objects_.back()->object->setWorldTransform(t);
  }
  rebuildPairs();  // before adding: the broadphase may ask the pair filter at once
  for (auto& o : objects_)
  {
    o->compound->getAabb(o->object->getWorldTransform(), o->aabb_min, o->aabb_max);
    world_->addCollisionObject(o->object.get());
  }
}

void CollisionChecker::rebuildPairs()
{
  pairs_.clear();
  const std::size_t n = objects_.size();
  auto& check = filter_->check;
  check.assign(n, std::vector<char>(n, 0));
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j)
    {
      const Object& a = *objects_[i];
      const Object& b = *objects_[j];
      if (!a.movable && !b.movable)
        continue;
      if (allowed_.count(ordered(a.name, b.name)))
        continue;
      pairs_.emplace_back(static_cast<int>(i), static_cast<int>(j));
      check[i][j] = check[j][i] = 1;
    }
  filter_->filter.check = &check;
}

double CollisionChecker::minObstacleExtent() const
{
  double m = std::numeric_limits<double>::infinity();
  for (const auto& l : model_->links())
    if (!l.movable)
      for (const auto& p : l.shapes)
        m = std::min(m, p.minExtent());
  for (const auto& o : obstacles_)
    m = std::min(m, o.type == ShapeType::Box ? o.dims.minCoeff()
                    : o.type == ShapeType::Sphere ? 2.0 * o.dims[0] : std::min(2.0 * o.dims[0], o.dims[1]));
  return m;
}

bool CollisionChecker::inCollision(const Config& q, Contact* contact)
{
  ++checks_;
  model_->linkFrames(q, frames_);
  for (auto& o : objects_)
  {
    if (!o->movable)
      continue;
    o->object->setWorldTransform(toBt(frames_[o->link]));
    o->compound->getAabb(o->object->getWorldTransform(), o->aabb_min, o->aabb_max);
  }
  return mode_ == Mode::PairTest ? pairTest(contact) : worldTest(contact);
}

bool CollisionChecker::pairTest(Contact* contact)
{
  for (const auto& p : pairs_)
  {
    Object& a = *objects_[p.first];
    Object& b = *objects_[p.second];
    if (!TestAabbAgainstAabb2(a.aabb_min, a.aabb_max, b.aabb_min, b.aabb_max))
      continue;
    PenetrationCallback cb;
    world_->contactPairTest(a.object.get(), b.object.get(), cb);
    if (cb.hit)
    {
      if (contact)
      {
        contact->first = a.name;
        contact->second = b.name;
        contact->depth = cb.depth;
      }
      return true;
    }
  }
  return false;
}

bool CollisionChecker::worldTest(Contact* contact)
{
  world_->performDiscreteCollisionDetection();
  btDispatcher* d = world_->getDispatcher();
  for (int m = 0; m < d->getNumManifolds(); ++m)
  {
    btPersistentManifold* man = d->getManifoldByIndexInternal(m);
    for (int c = 0; c < man->getNumContacts(); ++c)
    {
      if (man->getContactPoint(c).getDistance() < 0)
      {
        if (contact)
        {
          contact->first = objects_[man->getBody0()->getUserIndex()]->name;
          contact->second = objects_[man->getBody1()->getUserIndex()]->name;
          contact->depth = -man->getContactPoint(c).getDistance();
        }
        return true;
      }
    }
  }
  return false;
}

}  // namespace agsim_planning
