// The robot model and the collision world agsim_planning plans with: they live in agsim_motion (one home,
// shared with the validator and AICO's verdict); this header names them in agsim_planning.
#ifndef AGSIM_PLANNING_MOTION_H
#define AGSIM_PLANNING_MOTION_H

#include "agsim_motion/collision_checker.h"
#include "agsim_motion/robot_model.h"

namespace agsim_planning
{
using agsim_motion::CollisionChecker;
using agsim_motion::Config;
using agsim_motion::Contact;
using agsim_motion::JointLimits;
using agsim_motion::LinkGeometry;
using agsim_motion::Primitive;
using agsim_motion::RobotModel;
using agsim_motion::ShapeType;
using agsim_motion::WorldObstacle;
}  // namespace agsim_planning

#endif
