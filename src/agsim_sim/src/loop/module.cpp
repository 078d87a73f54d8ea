// agsim_sim._loop: the Simulator's per-step work compiled (used by agsim_sim/sim.py's fast path).
//
// Per physics step, exactly the Python reference's operations in the same order (controller.update:
// trajectory sample, errors, path-tolerance check; hardware_adapter.EffortAdapter: PID, velocity
// feed-forward, G(q) every k updates by KDL's ChainDynParam; physics.apply's clamp), then pybullet's
// setJointMotorControlArray / stepSimulation / getJointStates / getContactPoints called on the pybullet
// module itself. Whatever needs Python (a path-tolerance violation, the goal phase after the last point,
// contacts found) returns to the caller, which runs that step by the Python reference.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <agsim_motion/quintic_segment.hpp>

#include <kdl/chain.hpp>
#include <kdl/chaindynparam.hpp>
#include <kdl/jntarray.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace py = pybind11;
using Arr = py::array_t<double, py::array::c_style | py::array::forcecast>;
using BArr = py::array_t<bool, py::array::c_style>;

namespace {

std::vector<double> vec(const Arr& a, py::ssize_t size, const char* name) {
  if (a.size() != size) throw std::invalid_argument(std::string(name) + " has the wrong size");
  return std::vector<double>(a.data(), a.data() + size);
}

double* mut(Arr& a, py::ssize_t size, const char* name) {
  if (a.size() != size) throw std::invalid_argument(std::string(name) + " has the wrong size");
  return a.mutable_data();
}

/// G(q) of a KDL chain with its masses and centres of mass (all that gravity torques depend on).
///
/// ``compute``: one pass of the segment poses (KDL's Segment::pose) and one back along the chain,
/// G_i = g M_i e_z . (w_i x (c_i - o_i)) for a revolute joint (axis w_i through o_i), g M_i e_z . w_i for
/// a prismatic one, with M_i, c_i the mass and centre of mass of everything the joint moves: the
/// closed form of KDL's ChainDynParam::JntToGravity (RNE at rest), which ``compute_kdl`` runs.
class Gravity {
 public:
  explicit Gravity(double g) : g_(g) {}
  void add_segment(int type, const Arr& origin, const Arr& axis, const Arr& tip, double mass, const Arr& cog) {
    auto o = vec(origin, 3, "origin"), w = vec(axis, 3, "axis"), T = vec(tip, 16, "tip"), c = vec(cog, 3, "cog");
    KDL::Frame f(KDL::Rotation(T[0], T[1], T[2], T[4], T[5], T[6], T[8], T[9], T[10]), KDL::Vector(T[3], T[7], T[11]));
    KDL::Joint j;
    if (type == KDL::Joint::Fixed)
      j = KDL::Joint(KDL::Joint::Fixed);
    else if (type < KDL::Joint::TransAxis)
      j = KDL::Joint(KDL::Vector(o[0], o[1], o[2]), KDL::Vector(w[0], w[1], w[2]), KDL::Joint::RotAxis);
    else
      j = KDL::Joint(KDL::Vector(o[0], o[1], o[2]), KDL::Vector(w[0], w[1], w[2]), KDL::Joint::TransAxis);
    // Segment stores joint.pose(0)^-1 f_tip; getFrameToTip() returns joint.pose(0) f_tip (as agsim_aico's Chain)
    chain_.addSegment(KDL::Segment(j, f, KDL::RigidBodyInertia(mass, KDL::Vector(c[0], c[1], c[2]))));
  }
  void finish() {
    dyn_ = std::make_unique<KDL::ChainDynParam>(chain_, KDL::Vector(0.0, 0.0, -g_));
    q_.resize(chain_.getNrOfJoints());
    G_.resize(chain_.getNrOfJoints());
    const int ns = chain_.getNrOfSegments();
    joint_of_.assign(ns, -1);
    mass_.resize(ns);
    cog_.resize(ns);
    point_.resize(ns);
    axis_.resize(ns);
    mc_.resize(ns);
    int j = 0;
    for (int k = 0; k < ns; ++k) {
      const KDL::Segment& seg = chain_.getSegment(k);
      if (seg.getJoint().getType() != KDL::Joint::Fixed) joint_of_[k] = j++;
      mass_[k] = seg.getInertia().getMass();
      cog_[k] = seg.getInertia().getCOG();
    }
  }
  int joints() const { return chain_.getNrOfJoints(); }
  void compute(const double* q, double* out) {
    if (!dyn_) throw std::runtime_error("Gravity: finish() not called");
    const int ns = static_cast<int>(joint_of_.size());
    KDL::Frame T = KDL::Frame::Identity();
    for (int k = 0; k < ns; ++k) {
      const KDL::Segment& seg = chain_.getSegment(k);
      const int j = joint_of_[k];
      if (j >= 0) {
        const KDL::Joint& jt = seg.getJoint();
        point_[k] = T * jt.JointOrigin();
        axis_[k] = T.M * jt.JointAxis();
      }
      T = T * seg.pose(j >= 0 ? q[j] : 0.0);
      mc_[k] = mass_[k] * (T * cog_[k]);
    }
    double M = 0.0;
    KDL::Vector Mc = KDL::Vector::Zero();
    for (int k = ns - 1; k >= 0; --k) {
      M += mass_[k];
      Mc += mc_[k];
      const int j = joint_of_[k];
      if (j < 0) continue;
      const KDL::Vector& w = axis_[k];
      if (chain_.getSegment(k).getJoint().getType() < KDL::Joint::TransAxis) {
        const KDL::Vector r = Mc - M * point_[k];
        out[j] = g_ * (w.x() * r.y() - w.y() * r.x());
      } else {
        out[j] = g_ * M * w.z();
      }
    }
  }
  void compute_kdl(const double* q, double* out) {
    if (!dyn_) throw std::runtime_error("Gravity: finish() not called");
    const int n = joints();
    for (int i = 0; i < n; ++i) q_(i) = q[i];
    if (dyn_->JntToGravity(q_, G_) < 0) throw std::runtime_error("KDL JntToGravity failed");
    for (int i = 0; i < n; ++i) out[i] = G_(i);
  }
  py::array_t<double> call(const Arr& q, bool kdl) {
    auto v = vec(q, joints(), "q");
    py::array_t<double> out(joints());
    if (kdl)
      compute_kdl(v.data(), out.mutable_data());
    else
      compute(v.data(), out.mutable_data());
    return out;
  }

 private:
  double g_;
  KDL::Chain chain_;
  std::unique_ptr<KDL::ChainDynParam> dyn_;
  KDL::JntArray q_, G_;
  std::vector<int> joint_of_;
  std::vector<double> mass_;
  std::vector<KDL::Vector> cog_, point_, axis_, mc_;
};

py::object call(const py::object& f, const py::tuple& args, const py::dict& kw) {
  PyObject* r = PyObject_Call(f.ptr(), args.ptr(), kw.ptr());
  if (r == nullptr) throw py::error_already_set();
  return py::reinterpret_steal<py::object>(r);
}

enum Status { DONE = 0, CONTACTS = 1, PYTHON = 2 };

/// The loop: fixed gains and limits, pybullet handles; per run the trajectory and the controller's state.
class Loop {
 public:
  Loop(py::object pb, int body, py::list idx, int client, int64_t dt_ns, Arr p, Arr i, Arr d, Arr i_max, Arr vff,
       Arr effort_limit, std::shared_ptr<Gravity> gravity)
      : n_(static_cast<int>(py::len(idx))), dt_ns_(dt_ns), gravity_(std::move(gravity)) {
    // the gain and limit arrays are held, not copied: the loop reads them as they are at every run
    for (auto* a : {&p, &i, &d, &i_max, &vff, &effort_limit})
      if (a->size() != n_) throw std::invalid_argument("gains / limits: wrong size");
    p_arr_ = p;
    i_arr_ = i;
    d_arr_ = d;
    imax_arr_ = i_max;
    vff_arr_ = vff;
    lim_arr_ = effort_limit;
    if (gravity_ && gravity_->joints() != n_) throw std::invalid_argument("gravity chain: wrong number of joints");
    set_motors_ = pb.attr("setJointMotorControlArray");
    step_ = pb.attr("stepSimulation");
    states_ = pb.attr("getJointStates");
    contacts_ = pb.attr("getContactPoints");
    motor_args_ = py::make_tuple(body, idx, pb.attr("TORQUE_CONTROL"));
    // positional where pybullet's keyword list allows it (no keyword matching per call)
    states_args_ = py::make_tuple(body, idx, client);
    step_args_ = py::make_tuple(client);
    contact_args_ = py::make_tuple(body, body);
    kw_ = py::dict();
    kw_["physicsClientId"] = client;
    forces_ = py::list(n_);
    for (int j = 0; j < n_; ++j) forces_[j] = py::float_(0.0);
    empty_kw_ = py::dict();
    motor_kw_ = py::dict();
    motor_kw_["forces"] = forces_;
    motor_kw_["physicsClientId"] = client;
  }

  /// Run up to ``count`` steps from step number ``steps`` and the state (q, qd); ``i_error`` is updated in
  /// place. Returns (steps done, status, gravity updates, last_time or NaN, contact checks done, q, qd,
  /// G cache, out (7, n): q_des, qd_des, qdd_des, error, error_dot, tau requested, tau applied), all new arrays.
  py::tuple run(int count, int64_t steps, double last_time, bool has_last, const Arr& starts, const Arr& ends,
                const Arr& coefs, const Arr& p1, const Arr& q_in, const Arr& qd_in, Arr i_error, const Arr& g_in,
                int64_t updates, bool use_i, bool use_vff, bool gravity_on, int64_t gravity_every, int goal,
                double goal_start, double goal_end, const Arr& path_pos, const Arr& path_vel, int contact_every) {
    const int n = n_;
    const py::ssize_t m = starts.size();
    if (m < 1 || ends.size() != m || coefs.size() != m * n * 6 || p1.size() != m * n)
      throw std::invalid_argument("trajectory arrays differ in size");
    if (q_in.size() != n || qd_in.size() != n || g_in.size() != n) throw std::invalid_argument("state: wrong size");
    const agsim_motion::SegmentsView traj{starts.data(), ends.data(), coefs.data(), p1.data(), m, n};
    const double *pp = path_pos.data(), *pv = path_vel.size() == n ? path_vel.data() : nullptr;
    Arr q(n), qd(n), g_cache(n), out(std::vector<py::ssize_t>{7, n});
    double *Q = q.mutable_data(), *QD = qd.mutable_data(), *G = g_cache.mutable_data(), *O = out.mutable_data();
    std::copy(q_in.data(), q_in.data() + n, Q);
    std::copy(qd_in.data(), qd_in.data() + n, QD);
    std::copy(g_in.data(), g_in.data() + n, G);
    std::fill(O, O + 7 * n, 0.0);
    double* IE = mut(i_error, n, "i_error");
    const double *p_ = p_arr_.data(), *i_ = i_arr_.data(), *d_ = d_arr_.data(), *imax_ = imax_arr_.data(),
                 *vff_ = vff_arr_.data(), *lim_ = lim_arr_.data();
    const bool use_i_ = use_i, use_vff_ = use_vff;
    double *qdes = O, *qddes = O + n, *qdddes = O + 2 * n, *e = O + 3 * n, *ed = O + 4 * n, *tau = O + 5 * n,
           *tap = O + 6 * n;
    if (gravity_on && !gravity_) throw std::invalid_argument("gravity on without a chain");
    int done = 0, checks = 0;
    Status status = DONE;
    for (; done < count; ++done) {
      const double now = static_cast<double>(steps * dt_ns_) * 1e-9;
      const double dt = has_last ? now - last_time : 0.0;
      // Trajectory.sample: the controller's segment and sampling rule, agsim_motion/quintic_segment.hpp
      agsim_motion::sample(traj, now, qdes, qddes, qdddes);
      for (int j = 0; j < n; ++j) {
        e[j] = qdes[j] - Q[j];
        ed[j] = qddes[j] - QD[j];
      }
      if (goal) {  // JointTrajectoryController._check_goal: the path phase only; the rest is Python's
        if (now >= goal_end) {
          status = PYTHON;
          break;
        }
        if (now >= goal_start) {
          bool bad = false;
          for (int j = 0; j < n; ++j)
            bad = bad || std::abs(e[j]) > pp[j] || (pv != nullptr && std::abs(ed[j]) > pv[j]);
          if (bad) {
            status = PYTHON;
            break;
          }
        }
      }
      last_time = now;
      has_last = true;
      // EffortAdapter.update: PID (+ velocity feed-forward) (+ G(q))
      for (int j = 0; j < n; ++j) tau[j] = p_[j] * e[j] + d_[j] * ed[j];
      if (use_i_ && dt > 0.0) {
        for (int j = 0; j < n; ++j) {
          IE[j] += dt * e[j];
          tau[j] += std::min(std::max(i_[j] * IE[j], -imax_[j]), imax_[j]);
        }
      }
      if (use_vff_)
        for (int j = 0; j < n; ++j) tau[j] = tau[j] + vff_[j] * qddes[j];
      if (gravity_on) {
        if (updates % gravity_every == 0) gravity_->compute(Q, G);
        ++updates;
        for (int j = 0; j < n; ++j) tau[j] = tau[j] + G[j];
      }
      // Physics.apply, step, state: CPython calls with arguments built once (no allocation but the floats)
      for (int j = 0; j < n; ++j) {
        tap[j] = std::min(std::max(tau[j], -lim_[j]), lim_[j]);
        PyObject* f = PyFloat_FromDouble(tap[j]);
        if (f == nullptr) throw py::error_already_set();
        PyList_SetItem(forces_.ptr(), j, f);  // steals f, releases the previous float
      }
      call(set_motors_, motor_args_, motor_kw_);
      call(step_, step_args_, empty_kw_);
      ++steps;
      {
        py::object s = call(states_, states_args_, empty_kw_);
        if (!PyTuple_Check(s.ptr()) || PyTuple_GET_SIZE(s.ptr()) != n) throw std::runtime_error("getJointStates: bad result");
        for (int j = 0; j < n; ++j) {
          PyObject* sj = PyTuple_GET_ITEM(s.ptr(), j);
          Q[j] = PyFloat_AsDouble(PyTuple_GetItem(sj, 0));
          QD[j] = PyFloat_AsDouble(PyTuple_GetItem(sj, 1));
        }
        if (PyErr_Occurred()) throw py::error_already_set();
      }
      if (steps % contact_every == 0) {
        ++checks;
        py::object pts = call(contacts_, contact_args_, kw_);
        if (!pts.is_none() && PyObject_Length(pts.ptr()) > 0) {
          ++done;
          status = CONTACTS;
          break;
        }
      }
    }
    return py::make_tuple(done, static_cast<int>(status), updates, has_last ? last_time : NAN, checks, q, qd, g_cache,
                          out);
  }

 private:
  int n_;
  int64_t dt_ns_;
  std::shared_ptr<Gravity> gravity_;
  Arr p_arr_, i_arr_, d_arr_, imax_arr_, vff_arr_, lim_arr_;
  py::object set_motors_, step_, states_, contacts_;
  py::tuple motor_args_, states_args_, step_args_, contact_args_;
  py::dict kw_, motor_kw_, empty_kw_;
  py::list forces_;
};

}  // namespace

PYBIND11_MODULE(_loop, m) {
  m.doc() = "The Simulator's per-step loop compiled (C++17, orocos KDL): see agsim_sim.sim";
  m.attr("DONE") = static_cast<int>(DONE);
  m.attr("CONTACTS") = static_cast<int>(CONTACTS);
  m.attr("PYTHON") = static_cast<int>(PYTHON);
  py::class_<Gravity, std::shared_ptr<Gravity>>(m, "Gravity")
      .def(py::init<double>(), py::arg("g"))
      .def("add_segment", &Gravity::add_segment, py::arg("type"), py::arg("origin"), py::arg("axis"),
           py::arg("tip"), py::arg("mass"), py::arg("cog"))
      .def("finish", &Gravity::finish)
      .def_property_readonly("joints", &Gravity::joints)
      .def("__call__", &Gravity::call, py::arg("q"), py::arg("kdl") = false,
           "G(q) (n,): the closed form, or KDL's ChainDynParam::JntToGravity when kdl is true");
  py::class_<Loop>(m, "Loop")
      .def(py::init<py::object, int, py::list, int, int64_t, Arr, Arr, Arr, Arr, Arr, Arr, std::shared_ptr<Gravity>>(),
           py::arg("pb"), py::arg("body"), py::arg("idx"), py::arg("client"), py::arg("dt_ns"), py::arg("p"),
           py::arg("i"), py::arg("d"), py::arg("i_max"), py::arg("velocity_ff"), py::arg("effort_limit"),
           py::arg("gravity"))
      .def("run", &Loop::run);
}
