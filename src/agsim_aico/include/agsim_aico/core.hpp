// Compiled AICO sweeps (agsim_aico._core): the per-time-step kernels of agsim_aico/solver.py.
//
// The solver's arrays stay numpy arrays owned by the Python solver object; the Sweeper works on
// them in place (row-major (T+1, n, n) and (T+1, n) buffers), so the Python outer loop (stopping
// rules, best-sweep snapshot, result) is the numpy path's own code.
#pragma once

#include <Eigen/Dense>
#include <kdl/chain.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacsolver.hpp>

#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace agsim_aico {

constexpr int NMAX = 12;  // largest state dimension of the compiled path (the arm has 9, the unicycle 4)

using Mat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor, NMAX, NMAX + 1>;
using Vec = Eigen::Matrix<double, Eigen::Dynamic, 1, Eigen::ColMajor, NMAX, 1>;
using RowMat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using MapM = Eigen::Map<RowMat>;
using MapV = Eigen::Map<Eigen::VectorXd>;
using Jac3 = Eigen::Matrix<double, 3, Eigen::Dynamic, Eigen::ColMajor, 3, NMAX>;  // position Jacobian, no heap

struct NotPositiveDefinite : std::runtime_error {
  using std::runtime_error::runtime_error;
};
struct TimeUp : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// A KDL chain with its FK and Jacobian solvers (built from the segments of a PyKDL chain).
class Chain {
 public:
  /// One segment: KDL joint type (0 RotAxis .. 8 Fixed), joint origin and axis, frame to tip (4x4 row-major).
  void add_segment(int type, const Eigen::Vector3d& origin, const Eigen::Vector3d& axis, const Eigen::Matrix4d& tip);
  void finish();
  int joints() const { return chain_.getNrOfJoints(); }
  int segments() const { return chain_.getNrOfSegments(); }
  /// Origin of segment ``upto``'s tip (all segments when upto < 0) and its position Jacobian (3 x n).
  void point_jacobian(const double* q, int upto, Eigen::Vector3d& p, Jac3& J);
  /// The same with KDL's ChainFkSolverPos_recursive and ChainJntToJacSolver (the reference, for tests).
  void point_jacobian_kdl(const double* q, int upto, Eigen::Vector3d& p,
                          Jac3& J);

 private:
  KDL::Chain chain_;
  std::unique_ptr<KDL::ChainFkSolverPos_recursive> fk_;
  std::unique_ptr<KDL::ChainJntToJacSolver> jac_;
  KDL::JntArray q_;
  KDL::Jacobian J_;
  KDL::Frame f_;
};

/// One task term: phi(x), J(x) of a compiled task kind, with its targets (T+1, p) and precisions (T+1,).
struct Term {
  enum Kind { LINEAR, JOINT_LIMITS, EE_POSITION, TANK, CIRCLES } kind;
  int dim = 0;
  RowMat target;
  Eigen::VectorXd rho;
  RowMat C;               // LINEAR: phi = C x + d; CIRCLES: centres (k, 2)
  Eigen::VectorXd d;      // LINEAR offset; CIRCLES radii
  Eigen::VectorXd lo, hi; // JOINT_LIMITS bounds; TANK box
  double eps = 0.0;
  bool inclusive = false;  // JOINT_LIMITS: active at the bound too (q >= hi, q <= lo), not only beyond it
  std::shared_ptr<Chain> chain;
  std::vector<int> points;  // TANK: segment indices
};

class Sweeper {
 public:
  Sweeper(int n, int m, int T);

  // -- model: constant (A, a, B) or the unicycle; optional bounded control prior (3.2.1-3.2.2)
  void set_constant_model(const RowMat& A, const Eigen::VectorXd& a, const RowMat& B);
  void set_unicycle(double h, double mu, double gamma);
  void set_noise(const RowMat& Q, const RowMat& H, const RowMat& Hinv);
  void set_control_bounds(const Eigen::VectorXd& lo, const Eigen::VectorXd& hi, double precision, double hysteresis);
  void set_state_bounds(const Eigen::VectorXd& lo, const Eigen::VectorXd& hi);
  void set_options(double theta, int max_repeats, double s0_precision);

  // -- tasks
  void add_term(Term term) { terms_.push_back(std::move(term)); }

  // -- the solver's arrays (pointers into numpy buffers, valid while bound)
  void bind(double* Sinv, double* sinv, double* Vinv, double* vinv, double* R, double* r, double* A, double* a,
            double* B, double* Winv, double* E, double* ET, double* AtE, double* b, double* xhat);

  // -- kernels (solver.py's _linearize, _tasks, _bwd, _forward_sweep, _backward_sweep)
  void linearize(int t);
  void tasks(int t);
  void bwd(int t, bool sweep_start);  // sweep_start: R, r as they were at the start of the forward sweep
  int forward_sweep(bool cold, double alpha, bool linear, bool identity_A, double deadline);
  int backward_sweep(double alpha, bool linear, bool identity_A, double deadline);

  /// Cost of trajectory X (T+1, n) as Problem.cost: per-term task costs and the transition cost.
  double cost(const double* X, std::vector<double>& parts, bool linear);
  void task_phi(const Term& term, const double* x, int t, Vec& phi, Mat* J);
  int T() const { return T_; }
  const Term& term(int i) const { return terms_.at(static_cast<size_t>(i)); }

 private:
  void model_at(const double* x, Mat& A, Vec& a, Mat& B) const;
  void fwd(int t, bool identity_A);
  void belief(int t);
  int repeat(int t, bool forward, bool linear, double alpha);
  void pre_update(int t0, int t1, double alpha, bool linear);
  void clamp(double* x) const;
  void check_time(double deadline) const;
  void llt_solve(const Mat& M, Mat& rhs) const;

  int n_, m_, T_;
  bool unicycle_ = false, bounded_ = false, state_bounds_ = false;
  double h_ = 1, mu_ = 0, gamma_ = 0, kappa_ = 0, hyst_ = 0;
  double theta_ = 0.1, s0_ = 1e10;
  int max_repeats_ = 3;
  bool identity_model_ = false;
  bool constant_cached_ = false;  // constant model without control bounds: W^-1, E, A^T E computed once
  Mat Winv0_, E0_, AtE0_;
  Mat A0_, B0_, Q_, H_, Hinv_;
  Vec a0_, ulo_, uhi_, xlo_, xhi_;
  std::vector<Term> terms_;
  double *Sinv_ = nullptr, *sinv_ = nullptr, *Vinv_ = nullptr, *vinv_ = nullptr, *R_ = nullptr, *r_ = nullptr;
  double *A_ = nullptr, *a_ = nullptr, *B_ = nullptr, *Winv_ = nullptr, *E_ = nullptr, *ET_ = nullptr;
  double *AtE_ = nullptr, *b_ = nullptr, *xhat_ = nullptr;
  std::vector<double> Rb_, rb_;  // R, r at the start of a forward sweep
};

}  // namespace agsim_aico
