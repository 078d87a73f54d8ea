// Private helpers of agsim_planning_core's sources (not installed): the steady clock and the number
// formats of the refusal and report texts, so that every file words them alike.
#ifndef AGSIM_PLANNING_SRC_COMMON_H
#define AGSIM_PLANNING_SRC_COMMON_H

#include "agsim_planning/motion.h"

#include <Eigen/Core>

#include <chrono>
#include <sstream>
#include <string>

namespace agsim_planning
{
namespace detail
{
/// Steady-clock seconds: every deadline of the core is on this clock.
inline double now()
{
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

inline std::string fmt(const Eigen::Vector3d& p)
{
  std::ostringstream ss;
  ss.precision(4);
  ss << "(" << p.x() << ", " << p.y() << ", " << p.z() << ")";
  return ss.str();
}

inline std::string fmtd(double v, int prec = 3)
{
  std::ostringstream ss;
  ss.precision(prec);
  ss << v;
  return ss.str();
}

inline std::string contactText(const Contact& c)
{
  return c.first + " - " + c.second + " (depth " + fmtd(c.depth * 1000.0, 3) + " mm)";
}
}  // namespace detail
}  // namespace agsim_planning
#endif
