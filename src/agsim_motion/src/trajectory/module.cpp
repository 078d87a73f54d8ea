// agsim_motion._trajectory: vectorised calls over the controller's segment (quintic_segment.hpp) and its
// exact extrema (segment_extrema.hpp), for agsim_motion.trajectory. Every loop runs without the GIL.
#include "agsim_motion/quintic_segment.hpp"
#include "agsim_motion/segment_extrema.hpp"

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace py = pybind11;
using Arr = py::array_t<double, py::array::c_style | py::array::forcecast>;
namespace am = agsim_motion;

namespace
{
void need(bool ok, const std::string& what)
{
  if (!ok)
    throw std::invalid_argument(what);
}

/// (K, n, 6) coefficients of K segments of n joints; the kind is what is given (velocities at both ends:
/// cubic; and accelerations: quintic), as QuinticSplineSegment. None is passed as an empty array.
Arr coefficients(const Arr& T, const Arr& p0, const Arr& p1, const Arr& v0, const Arr& v1, const Arr& a0,
                 const Arr& a1)
{
  need(p0.ndim() == 2, "p0 must be (K, n)");
  const py::ssize_t K = p0.shape(0), n = p0.shape(1);
  need(T.size() == K, "T must have one duration per segment (K = " + std::to_string(K) + ")");
  need(p1.ndim() == 2 && p1.shape(0) == K && p1.shape(1) == n, "p1 must be (K, n) like p0");
  const bool hv = v0.size() > 0 && v1.size() > 0, ha = hv && a0.size() > 0 && a1.size() > 0;
  for (const Arr* a : { &v0, &v1, &a0, &a1 })
    need(a->size() == 0 || a->size() == K * n, "v0, v1, a0, a1 must be (K, n) like p0, or None");
  const am::SegmentKind kind = ha ? am::SegmentKind::Quintic : hv ? am::SegmentKind::Cubic : am::SegmentKind::Linear;
  Arr out(std::vector<py::ssize_t>{ K, n, 6 });
  const double *t = T.data(), *P0 = p0.data(), *P1 = p1.data();
  const double *V0 = hv ? v0.data() : nullptr, *V1 = hv ? v1.data() : nullptr;
  const double *A0 = ha ? a0.data() : nullptr, *A1 = ha ? a1.data() : nullptr;
  double* C = out.mutable_data();
  {
    py::gil_scoped_release free;
    for (py::ssize_t k = 0; k < K; ++k)
      for (py::ssize_t j = 0; j < n; ++j)
      {
        const py::ssize_t i = k * n + j;
        am::segment_coefficients(kind, t[k], P0[i], P1[i], hv ? V0[i] : 0.0, hv ? V1[i] : 0.0, ha ? A0[i] : 0.0,
                                 ha ? A1[i] : 0.0, C + 6 * i);
      }
  }
  return out;
}

/// Exact (min, max) (K, n) each of the ``derivative``-th derivative over every segment.
py::tuple extrema(const Arr& coefs, const Arr& durations, int derivative)
{
  need(coefs.ndim() == 3 && coefs.shape(2) == 6, "coefs must be (K, n, 6)");
  need(derivative >= 0 && derivative <= 3, "derivative must be 0 (position), 1, 2 or 3 (jerk)");
  const py::ssize_t K = coefs.shape(0), n = coefs.shape(1);
  need(durations.size() == K, "durations must have one entry per segment (K = " + std::to_string(K) + ")");
  Arr lo(std::vector<py::ssize_t>{ K, n }), hi(std::vector<py::ssize_t>{ K, n });
  const double *C = coefs.data(), *T = durations.data();
  double *L = lo.mutable_data(), *H = hi.mutable_data();
  {
    py::gil_scoped_release free;
    for (py::ssize_t k = 0; k < K; ++k)
      for (py::ssize_t j = 0; j < n; ++j)
        am::segment_extrema(C + 6 * (k * n + j), T[k], derivative, L + k * n + j, H + k * n + j);
  }
  return py::make_tuple(lo, hi);
}

/// Position, velocity, acceleration (K, n) of coefficients (K, n, 6) at local times s (K,).
py::tuple evaluate(const Arr& coefs, const Arr& s)
{
  need(coefs.ndim() == 3 && coefs.shape(2) == 6, "coefs must be (K, n, 6)");
  const py::ssize_t K = coefs.shape(0), n = coefs.shape(1);
  need(s.size() == K, "s must have one time per segment");
  Arr p(std::vector<py::ssize_t>{ K, n }), v(std::vector<py::ssize_t>{ K, n }), a(std::vector<py::ssize_t>{ K, n });
  const double *C = coefs.data(), *S = s.data();
  double *P = p.mutable_data(), *V = v.mutable_data(), *A = a.mutable_data();
  {
    py::gil_scoped_release free;
    for (py::ssize_t k = 0; k < K; ++k)
      for (py::ssize_t j = 0; j < n; ++j)
      {
        const double* c = C + 6 * (k * n + j);
        P[k * n + j] = am::position(c, S[k]);
        V[k * n + j] = am::velocity(c, S[k]);
        A[k * n + j] = am::acceleration(c, S[k]);
      }
  }
  return py::make_tuple(p, v, a);
}

/// A trajectory stored in blocks (Trajectory._blocks: (coefs (m_b, n, 6), p0, p1 (m_b, n)) each), read
/// as one sequence of segments.
struct Blocks
{
  std::vector<Arr> coefs, p1;
  std::vector<py::ssize_t> first;  // index of each block's first segment
  py::ssize_t m = 0, n = 0;

  Blocks(const py::sequence& blocks, py::ssize_t segments)
  {
    for (py::handle b : blocks)
    {
      auto t = py::reinterpret_borrow<py::sequence>(b);
      need(py::len(t) >= 2, "a block is (coefs, p0, p1) or (coefs, p1)");
      Arr c = t[0].cast<Arr>(), e = t[py::len(t) - 1].cast<Arr>();
      need(c.ndim() == 3 && c.shape(2) == 6, "block coefs must be (m, n, 6)");
      if (coefs.empty())
        n = c.shape(1);
      need(c.shape(1) == n && e.size() == c.shape(0) * n, "blocks differ in joints or end positions");
      first.push_back(m);
      m += c.shape(0);
      coefs.push_back(c);
      p1.push_back(e);
    }
    need(m == segments && m >= 1, "starts / ends and the blocks' segments differ in number (or none)");
  }
  void at(py::ssize_t k, const double** c, const double** e) const
  {
    std::size_t b = first.size() - 1;
    while (b > 0 && k < first[b])
      --b;
    const py::ssize_t i = k - first[b];
    *c = coefs[b].data() + i * n * 6;
    *e = p1[b].data() + i * n;
  }
};

/// Dense sampling (P, V, A) (N, n) at times ts of the trajectory (starts, ends, blocks).
py::tuple sample_many(const Arr& starts, const Arr& ends, const py::sequence& blocks, const Arr& ts)
{
  need(ends.size() == starts.size(), "starts and ends differ in length");
  const Blocks B(blocks, starts.size());
  const py::ssize_t N = ts.size(), n = B.n, m = B.m;
  Arr P(std::vector<py::ssize_t>{ N, n }), V(std::vector<py::ssize_t>{ N, n }), A(std::vector<py::ssize_t>{ N, n });
  const double *st = starts.data(), *en = ends.data(), *t = ts.data();
  double *p = P.mutable_data(), *v = V.mutable_data(), *a = A.mutable_data();
  {
    py::gil_scoped_release free;
    for (py::ssize_t i = 0; i < N; ++i)
    {
      const py::ssize_t k = am::active_segment(st, m, t[i]);
      const double *c, *e;
      B.at(k, &c, &e);
      am::sample_segment(st[k], en[k], c, e, static_cast<int>(n), t[i], p + i * n, v + i * n, a + i * n);
    }
  }
  return py::make_tuple(P, V, A);
}

/// One segment (coefs (n, 6), end positions (n,)) over [t0, t1] sampled at t: (p, v, a) (n,) each.
py::tuple sample_segment(double t0, double t1, const Arr& c, const Arr& p1, double t)
{
  const py::ssize_t n = p1.size();
  need(c.size() == 6 * n, "coefs must be (n, 6) with n = len(p1)");
  Arr p(n), v(n), a(n);
  am::sample_segment(t0, t1, c.data(), p1.data(), static_cast<int>(n), t, p.mutable_data(), v.mutable_data(),
                     a.mutable_data());
  return py::make_tuple(p, v, a);
}
}  // namespace

PYBIND11_MODULE(_trajectory, m)
{
  m.doc() = "The controller's spline segment (agsim_motion/quintic_segment.hpp) and its exact extrema "
            "(segment_extrema.hpp), vectorised; see agsim_motion.trajectory";
  const Arr none(std::vector<py::ssize_t>{ 0 });
  m.def("coefficients", &coefficients, py::arg("T"), py::arg("p0"), py::arg("p1"), py::arg("v0") = none,
        py::arg("v1") = none, py::arg("a0") = none, py::arg("a1") = none,
        "(K, n, 6) coefficients of t^k of K segments (durations T (K,), ends (K, n)): linear, cubic with "
        "velocities, quintic with velocities and accelerations; a duration <= 0 gives the end state");
  m.def("extrema", &extrema, py::arg("coefs"), py::arg("durations"), py::arg("derivative") = 0,
        "exact (min, max) (K, n) over each segment of the derivative-th derivative (0 position .. 3 jerk)");
  m.def("evaluate", &evaluate, py::arg("coefs"), py::arg("s"),
        "(p, v, a) (K, n) of coefficients (K, n, 6) at local times s (K,)");
  m.def("sample_many", &sample_many, py::arg("starts"), py::arg("ends"), py::arg("blocks"), py::arg("ts"),
        "(P, V, A) (N, n) at times ts with the controller's rule (last segment starting at or before t; at rest "
        "outside a segment's span); blocks: [(coefs, [p0,] p1), ...] in segment order");
  m.def("sample_segment", &sample_segment, py::arg("t0"), py::arg("t1"), py::arg("coefs"), py::arg("p1"),
        py::arg("t"), "(p, v, a) (n,) of one segment at t (the controller's rule)");
}
