// The per-time-step kernels of agsim_aico/solver.py (see its docstring for the equations, 3.1.44-3.1.58):
// the same operations in the same order, on the solver's own numpy arrays.
#include "agsim_aico/core.hpp"

#include <time.h>

#include <algorithm>
#include <cmath>

namespace agsim_aico {

// ---------------------------------------------------------------------------------------------- chain
void Chain::add_segment(int type, const Eigen::Vector3d& origin, const Eigen::Vector3d& axis,
                        const Eigen::Matrix4d& tip) {
  KDL::Frame f(KDL::Rotation(tip(0, 0), tip(0, 1), tip(0, 2), tip(1, 0), tip(1, 1), tip(1, 2), tip(2, 0), tip(2, 1),
                             tip(2, 2)),
               KDL::Vector(tip(0, 3), tip(1, 3), tip(2, 3)));
  KDL::Vector o(origin(0), origin(1), origin(2)), w(axis(0), axis(1), axis(2));
  KDL::Joint j;
  if (type == KDL::Joint::Fixed) {
    j = KDL::Joint(KDL::Joint::Fixed);
  } else if (type < KDL::Joint::TransAxis) {
    j = KDL::Joint(o, w, KDL::Joint::RotAxis);
  } else {
    j = KDL::Joint(o, w, KDL::Joint::TransAxis);
  }
  // Segment stores joint.pose(0)^-1 f_tip and getFrameToTip() returns joint.pose(0) f_tip: passing the
  // PyKDL segment's getFrameToTip() rebuilds the same segment
  chain_.addSegment(KDL::Segment(j, f));
}

void Chain::finish() {
  fk_ = std::make_unique<KDL::ChainFkSolverPos_recursive>(chain_);
  jac_ = std::make_unique<KDL::ChainJntToJacSolver>(chain_);
  q_.resize(chain_.getNrOfJoints());
  J_.resize(chain_.getNrOfJoints());
}

void Chain::point_jacobian_kdl(const double* q, int upto, Eigen::Vector3d& p,
                               Jac3& J) {
  const int nj = chain_.getNrOfJoints();
  for (int i = 0; i < nj; ++i) q_(i) = q[i];
  const int seg = upto < 0 ? -1 : upto + 1;
  if (fk_->JntToCart(q_, f_, seg) < 0 || jac_->JntToJac(q_, J_, seg) < 0)
    throw std::runtime_error("KDL solver failed");
  p << f_.p.x(), f_.p.y(), f_.p.z();
  J.resize(3, nj);
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < nj; ++k) J(i, k) = J_(i, k);
}

void Chain::point_jacobian(const double* q, int upto, Eigen::Vector3d& p,
                           Jac3& J) {
  // One pass of KDL's segment poses (what ChainFkSolverPos_recursive multiplies), keeping each moving
  // joint's world axis and origin: column k of the position Jacobian is w_k x (p - o_k) (revolute) or
  // w_k (prismatic), as ChainJntToJacSolver's twists give, with half of the two solvers' work.
  const int nseg = upto < 0 ? static_cast<int>(chain_.getNrOfSegments()) : upto + 1;
  const int nj = chain_.getNrOfJoints();
  KDL::Frame F = KDL::Frame::Identity();
  KDL::Vector axes[NMAX], origins[NMAX];
  bool prismatic[NMAX];
  int k = 0;
  for (int i = 0; i < nseg; ++i) {
    const KDL::Segment& s = chain_.getSegment(i);
    const KDL::Joint& j = s.getJoint();
    double qi = 0.0;
    if (j.getType() != KDL::Joint::Fixed) {
      if (k >= NMAX) throw std::runtime_error("chain has too many joints");
      axes[k] = F.M * j.JointAxis();
      origins[k] = F * j.JointOrigin();
      prismatic[k] = j.getType() >= KDL::Joint::TransAxis;
      qi = q[k];
      ++k;
    }
    F = F * s.pose(qi);
  }
  p << F.p.x(), F.p.y(), F.p.z();
  J.setZero(3, nj);
  for (int c = 0; c < k; ++c) {
    const KDL::Vector col = prismatic[c] ? axes[c] : axes[c] * (F.p - origins[c]);
    J(0, c) = col.x();
    J(1, c) = col.y();
    J(2, c) = col.z();
  }
}

// ---------------------------------------------------------------------------------------------- set-up
Sweeper::Sweeper(int n, int m, int T) : n_(n), m_(m), T_(T) {
  if (n < 1 || n > NMAX || m < 1 || m > NMAX) throw std::invalid_argument("state/control dimension out of range");
}

void Sweeper::set_constant_model(const RowMat& A, const Eigen::VectorXd& a, const RowMat& B) {
  A0_ = A;
  a0_ = a;
  B0_ = B;
}

void Sweeper::set_unicycle(double h, double mu, double gamma) {
  unicycle_ = true;
  h_ = h;
  mu_ = mu;
  gamma_ = gamma;
}

void Sweeper::set_noise(const RowMat& Q, const RowMat& H, const RowMat& Hinv) {
  Q_ = Q;
  H_ = H;
  Hinv_ = Hinv;
}

void Sweeper::set_control_bounds(const Eigen::VectorXd& lo, const Eigen::VectorXd& hi, double precision,
                                 double hysteresis) {
  bounded_ = true;
  ulo_ = lo;
  uhi_ = hi;
  kappa_ = precision;
  hyst_ = hysteresis;
}

void Sweeper::set_state_bounds(const Eigen::VectorXd& lo, const Eigen::VectorXd& hi) {
  state_bounds_ = true;
  xlo_ = lo;
  xhi_ = hi;
}

void Sweeper::set_options(double theta, int max_repeats, double s0_precision) {
  theta_ = theta;
  max_repeats_ = max_repeats;
  s0_ = s0_precision;
}

void Sweeper::bind(double* Sinv, double* sinv, double* Vinv, double* vinv, double* R, double* r, double* A, double* a,
                   double* B, double* Winv, double* E, double* ET, double* AtE, double* b, double* xhat) {
  Sinv_ = Sinv;
  sinv_ = sinv;
  Vinv_ = Vinv;
  vinv_ = vinv;
  R_ = R;
  r_ = r;
  A_ = A;
  a_ = a;
  B_ = B;
  Winv_ = Winv;
  E_ = E;
  ET_ = ET;
  AtE_ = AtE;
  b_ = b;
  xhat_ = xhat;
  Rb_.assign(static_cast<size_t>((T_ + 1) * n_ * n_), 0.0);
  rb_.assign(static_cast<size_t>((T_ + 1) * n_), 0.0);
}

// ---------------------------------------------------------------------------------------------- helpers
void Sweeper::llt_solve(const Mat& M, Mat& rhs) const {
  Eigen::LLT<Mat> llt(M);
  // LAPACK's potrf (the numpy path) also rejects a non-positive or NaN pivot
  bool ok = llt.info() == Eigen::Success;
  const auto& L = llt.matrixLLT();
  for (int i = 0; ok && i < L.rows(); ++i) ok = L(i, i) > 0.0;
  if (!ok) throw NotPositiveDefinite("matrix not positive definite (Cholesky failed)");
  llt.solveInPlace(rhs);
}

void Sweeper::clamp(double* x) const {
  if (!state_bounds_) return;
  for (int i = 0; i < n_; ++i) x[i] = std::min(std::max(x[i], xlo_(i)), xhi_(i));
}

void Sweeper::check_time(double deadline) const {
  if (!std::isfinite(deadline)) return;
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);  // = Python's time.perf_counter() on Linux
  if (ts.tv_sec + 1e-9 * ts.tv_nsec > deadline) throw TimeUp("time budget exhausted");
}

// ---------------------------------------------------------------------------------------------- model
void Sweeper::model_at(const double* xp, Mat& A, Vec& a, Mat& B) const {
  if (!unicycle_) {
    A = A0_;
    a = a0_;
    B = B0_;
    return;
  }
  // UnicycleModel.linearize (5.2.6-5.2.9): A = I + h df/dx, B = h df/du, a = h (f - df/dx x), u_bar = 0
  Eigen::Map<const Eigen::VectorXd> x(xp, 4);
  const double th = x(2), v = x(3);
  Mat fx = Mat::Zero(4, 4);
  fx(0, 2) = -v * std::sin(th);
  fx(0, 3) = std::cos(th);
  fx(1, 2) = v * std::cos(th);
  fx(1, 3) = std::sin(th);
  Vec f(4);
  f << v * std::cos(th) + mu_, v * std::sin(th) + gamma_, 0.0, 0.0;
  A = Mat::Identity(4, 4) + h_ * fx;
  B = Mat::Zero(4, 1);
  B(2, 0) = h_;
  a = h_ * (f - fx * x);
}

void Sweeper::linearize(int t) {
  const int n = n_, m = m_;
  MapV x(xhat_ + t * n, n);
  Mat A(n, n), B(n, m);
  Vec a(n);
  model_at(xhat_ + t * n, A, a, B);
  Mat W(n, n);
  if (constant_cached_) {
    W.setZero();  // unused: W^-1 is cached
  } else if (bounded_) {  // Model.bounded_transition at the estimated control of this step (solver._linearize)
    const int nxt = std::min(t + 1, T_);
    Vec d = MapV(xhat_ + nxt * n, n) - A * x - a;
    Vec U(m);
    if (t == T_) {
      U.setZero();
    } else {
      Mat BtB = B.transpose() * B;
      U = BtB.partialPivLu().solve(B.transpose() * d);
    }
    Vec hv = Vec::Zero(m);
    Mat Hh = H_;
    for (int k = 0; k < m; ++k) {
      const double band = hyst_ * (uhi_(k) - ulo_(k));
      const double up = U(k) > uhi_(k) - band ? kappa_ : 0.0, lo = U(k) < ulo_(k) + band ? kappa_ : 0.0;
      hv(k) = up * uhi_(k) + lo * ulo_(k);
      Hh(k, k) += up + lo;
    }
    Mat Hhinv = Hh.partialPivLu().inverse();
    a = a + B * (Hhinv * hv);
    W = Q_ + B * Hhinv * B.transpose();
  } else {
    W = Q_ + B * Hinv_ * B.transpose();
  }
  MapM(A_ + t * n * n, n, n) = A;
  MapV(a_ + t * n, n) = a;
  MapM(B_ + t * n * m, n, m) = B;
  if (!constant_cached_) {
    Winv0_ = W.partialPivLu().inverse();
    E0_ = Winv0_ * A;
    AtE0_ = A.transpose() * E0_;
    constant_cached_ = !unicycle_ && !bounded_;
  }
  MapM(Winv_ + t * n * n, n, n) = Winv0_;
  MapM(E_ + t * n * n, n, n) = E0_;
  MapM(ET_ + t * n * n, n, n) = E0_.transpose();
  MapM(AtE_ + t * n * n, n, n) = AtE0_;
}

// ---------------------------------------------------------------------------------------------- tasks
void Sweeper::task_phi(const Term& term, const double* xp, int /*t*/, Vec& phi, Mat* J) {
  const int n = n_;
  Eigen::Map<const Eigen::VectorXd> x(xp, n);
  phi.resize(term.dim);
  if (J) J->setZero(term.dim, n);
  switch (term.kind) {
    case Term::LINEAR:
      phi = term.C * x + term.d;
      if (J) *J = term.C;
      break;
    case Term::JOINT_LIMITS:
      for (int j = 0; j < term.dim; ++j) {
        const bool over = term.inclusive ? x(j) >= term.hi(j) : x(j) > term.hi(j);
        const bool under = term.inclusive ? x(j) <= term.lo(j) : x(j) < term.lo(j);
        phi(j) = (over ? x(j) - term.hi(j) : 0.0) + (under ? x(j) - term.lo(j) : 0.0);
        if (J) (*J)(j, j) = (over || under) ? 1.0 : 0.0;
      }
      break;
    case Term::EE_POSITION: {
      Eigen::Vector3d p;
      Jac3 Jp;
      term.chain->point_jacobian(xp, -1, p, Jp);
      phi = p;
      if (J) *J = Jp;
      break;
    }
    case Term::TANK: {  // TankCollision: sum over points of (d - eps)^2 where the box distance d < eps
      phi(0) = 0.0;
      const Eigen::Vector3d lo = term.lo, hi = term.hi;
      const Eigen::Vector3d c = 0.5 * (lo + hi), half = 0.5 * (hi - lo);
      Eigen::Vector3d p;
      Jac3 Jp;
      for (int si : term.points) {
        term.chain->point_jacobian(xp, si, p, Jp);
        const Eigen::Vector3d q = p - c;
        const Eigen::Vector3d av = q.cwiseAbs() - half;
        const Eigen::Vector3d outside = av.cwiseMax(0.0);
        const double dout = outside.norm();
        int k = 0;
        for (int i = 1; i < 3; ++i)
          if (av(i) > av(k)) k = i;
        const double d = dout > 0 ? dout : av(k);
        if (!(d < term.eps)) continue;
        Eigen::Vector3d g = Eigen::Vector3d::Zero();
        auto sgn = [](double v) { return static_cast<double>((v > 0) - (v < 0)); };
        if (dout > 0) {
          for (int i = 0; i < 3; ++i) g(i) = sgn(q(i)) * outside(i) / std::max(dout, 1e-12);
        } else {
          g(k) = sgn(q(k));
        }
        phi(0) += (d - term.eps) * (d - term.eps);
        if (J) J->row(0) += 2 * (d - term.eps) * (g.transpose() * Jp);
      }
      break;
    }
    case Term::CIRCLES: {  // CircleCollision (5.2.13-5.2.14)
      phi(0) = 0.0;
      double gx = 0.0, gy = 0.0;
      for (int i = 0; i < term.C.rows(); ++i) {
        const double dx = x(0) - term.C(i, 0), dy = x(1) - term.C(i, 1);
        const double dist = std::max(std::sqrt(dx * dx + dy * dy), 1e-9);
        const double d = dist - term.d(i);
        if (!(d < term.eps)) continue;
        phi(0) += (d - term.eps) * (d - term.eps);
        gx += 2 * (d - term.eps) * dx / dist;
        gy += 2 * (d - term.eps) * dy / dist;
      }
      if (J) {
        (*J)(0, 0) = gx;
        (*J)(0, 1) = gy;
      }
      break;
    }
  }
}

void Sweeper::tasks(int t) {  // Problem.task_messages: r_t, R_t (3.1.53-3.1.54)
  const int n = n_;
  MapM R(R_ + t * n * n, n, n);
  MapV r(r_ + t * n, n);
  R.setZero();
  r.setZero();
  const double* xp = xhat_ + t * n;
  Eigen::Map<const Eigen::VectorXd> x(xp, n);
  Vec phi;
  Mat J;
  for (Term& term : terms_) {
    const double rho = term.rho(t);
    if (rho == 0.0) continue;
    task_phi(term, xp, t, phi, &J);
    Vec e = term.target.row(t).transpose() - phi + J * x;
    r += rho * (J.transpose() * e);
    R += rho * (J.transpose() * J);
  }
}

// ---------------------------------------------------------------------------------------------- messages
void Sweeper::fwd(int t, bool identity_A) {  // solver._fwd
  const int n = n_;
  const int s = t - 1;
  Mat rhs(n, n + 1);
  rhs.leftCols(n) = MapM(ET_ + s * n * n, n, n);
  rhs.col(n) = MapV(sinv_ + s * n, n) + MapV(r_ + s * n, n);
  Mat M = MapM(Sinv_ + s * n * n, n, n) + MapM(R_ + s * n * n, n, n) + MapM(AtE_ + s * n * n, n, n);
  llt_solve(M, rhs);
  Mat EY = MapM(E_ + s * n * n, n, n) * rhs;
  Mat S = MapM(Winv_ + s * n * n, n, n) - EY.leftCols(n);
  MapM(Sinv_ + t * n * n, n, n) = S;
  if (identity_A)
    MapV(sinv_ + t * n, n) = EY.col(n);
  else
    MapV(sinv_ + t * n, n) = S * MapV(a_ + s * n, n) + EY.col(n);
}

void Sweeper::bwd(int t, bool sweep_start) {  // solver._bwd with (R, r) = sweep-start copies or the current ones
  const int n = n_;
  if (t == T_) {
    MapM(Vinv_ + t * n * n, n, n).setZero();
    MapV(vinv_ + t * n, n).setZero();
    return;
  }
  const double* Rp = sweep_start ? Rb_.data() : R_;
  const double* rp = sweep_start ? rb_.data() : r_;
  const int u = t + 1;
  Mat Winv = MapM(Winv_ + t * n * n, n, n);
  Mat rhs(n, n + 1);
  rhs.leftCols(n) = Winv;
  rhs.col(n) = MapV(vinv_ + u * n, n) + Eigen::Map<const Eigen::VectorXd>(rp + u * n, n);
  Mat M = MapM(Vinv_ + u * n * n, n, n) + Eigen::Map<const RowMat>(Rp + u * n * n, n, n) + Winv;
  llt_solve(M, rhs);
  Mat WY = Winv * rhs;
  Mat G = Winv - WY.leftCols(n);
  if (identity_model_) {
    MapM(Vinv_ + t * n * n, n, n) = G;
    MapV(vinv_ + t * n, n) = WY.col(n);
    return;
  }
  Vec g = WY.col(n) - G * MapV(a_ + t * n, n);
  Mat A = MapM(A_ + t * n * n, n, n);
  MapM(Vinv_ + t * n * n, n, n) = A.transpose() * G * A;
  MapV(vinv_ + t * n, n) = A.transpose() * g;
}

void Sweeper::belief(int t) {  // solver._belief
  const int n = n_;
  Mat M = MapM(Sinv_ + t * n * n, n, n) + MapM(Vinv_ + t * n * n, n, n) + MapM(R_ + t * n * n, n, n);
  Mat rhs = MapV(sinv_ + t * n, n) + MapV(vinv_ + t * n, n) + MapV(r_ + t * n, n);
  llt_solve(M, rhs);
  MapV(b_ + t * n, n) = rhs.col(0);
}

int Sweeper::repeat(int t, bool forward, bool linear, double alpha) {  // solver._repeat
  const int n = n_;
  int count = 0;
  MapV xh(xhat_ + t * n, n), b(b_ + t * n, n);
  for (int k = 0; k < max_repeats_; ++k) {
    if ((xh - b).squaredNorm() <= theta_) break;
    ++count;
    xh = (1 - alpha) * xh + alpha * b;
    clamp(xhat_ + t * n);
    tasks(t);
    if (!linear) {
      linearize(t);
      bwd(t, forward);
    }
    belief(t);
  }
  return count;
}

void Sweeper::pre_update(int t0, int t1, double alpha, bool linear) {  // solver._pre_update_range over t0..t1-1
  const int n = n_;
  for (int t = t0; t < t1; ++t) {
    MapV xh(xhat_ + t * n, n);
    xh = (1 - alpha) * xh + alpha * MapV(b_ + t * n, n);
    clamp(xhat_ + t * n);
  }
  for (int t = t0; t < t1; ++t) tasks(t);
  if (!linear) {
    linearize(0);
    for (int t = t0; t < t1; ++t) linearize(t);
  }
}

int Sweeper::forward_sweep(bool cold, double alpha, bool linear, bool identity_A, double deadline) {
  const int n = n_;
  identity_model_ = identity_A;
  std::copy(R_, R_ + (T_ + 1) * n * n, Rb_.begin());
  std::copy(r_, r_ + (T_ + 1) * n, rb_.begin());
  if (!cold) pre_update(1, T_ + 1, alpha, linear);
  int count = 0;
  for (int t = 1; t <= T_; ++t) {
    fwd(t, identity_A);
    if (cold) {
      Mat rhs = MapV(sinv_ + t * n, n);
      llt_solve(MapM(Sinv_ + t * n * n, n, n), rhs);
      MapV(xhat_ + t * n, n) = rhs.col(0);
      clamp(xhat_ + t * n);
      tasks(t);
      if (!linear) linearize(t);
    }
    if (!linear) bwd(t, true);
    belief(t);
    count += repeat(t, true, linear, alpha);
    check_time(deadline);
  }
  return count;
}

int Sweeper::backward_sweep(double alpha, bool linear, bool identity_A, double deadline) {
  identity_model_ = identity_A;
  pre_update(1, bounded_ ? T_ + 1 : T_, alpha, linear);
  int count = 0;
  for (int t = T_ - 1; t >= 1; --t) {
    bwd(t, false);
    belief(t);
    count += repeat(t, false, linear, alpha);
    check_time(deadline);
  }
  fwd(T_, identity_A);
  belief(T_);
  return count;
}

// ---------------------------------------------------------------------------------------------- cost
double Sweeper::cost(const double* X, std::vector<double>& parts, bool linear) {
  const int n = n_;
  parts.assign(terms_.size() + 1, 0.0);
  Vec phi;
  for (size_t i = 0; i < terms_.size(); ++i) {
    const Term& term = terms_[i];
    double c = 0.0;
    for (int t = 0; t <= T_; ++t) {
      task_phi(term, X + t * n, t, phi, nullptr);
      c += term.rho(t) * (term.target.row(t).transpose() - phi).squaredNorm();
    }
    parts[i] = c;
  }
  // Problem.transition_cost: d_t^T (Q + B H^-1 B^T)^-1 d_t with the model's plain linearisation
  double c = 0.0;
  Mat Winv;
  for (int t = 0; t < T_; ++t) {
    Eigen::Map<const Eigen::VectorXd> x(X + t * n, n), x1(X + (t + 1) * n, n);
    Mat A(n, n), B(n, m_);
    Vec a(n);
    model_at(X + t * n, A, a, B);
    if (!linear || t == 0) Winv = (Q_ + B * Hinv_ * B.transpose()).partialPivLu().inverse();
    Vec d = x1 - (A * x + a);
    c += d.dot(Winv * d);
  }
  parts.back() = c;
  double total = 0.0;
  for (double p : parts) total += p;
  return total;
}

}  // namespace agsim_aico
