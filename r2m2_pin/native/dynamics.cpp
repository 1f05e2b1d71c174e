// Pinocchio's calls of one right-hand side (r2m2_pin.dynamics), made from C++ on the caller's
// own pinocchio.Model, Data and external-force vector (shared with Python through
// Boost.Python): two calls instead of some twenty, each with the same algorithms and inputs.
#include <eigenpy/eigenpy.hpp>
#if __has_include(<pinocchio/multibody/model.hpp>)
#include <pinocchio/multibody/data.hpp>
#include <pinocchio/multibody/model.hpp>
#else
#include <pinocchio/multibody.hpp>
#endif
#include <pinocchio/algorithm/center-of-mass.hpp>
#include <pinocchio/algorithm/centroidal.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/rnea.hpp>

#include <boost/python.hpp>
#include <algorithm>
#include <cstdint>
#include <stdexcept>
#include <vector>

namespace bp = boost::python;
namespace pin = pinocchio;
using Model = pin::Model;
using Data = pin::Data;
using Force = pin::Force;
using ForceVector = pin::container::aligned_vector<Force>;
using Vec = Eigen::VectorXd;
using IntVec = Eigen::VectorXi;
using RowMat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using Vec6 = Eigen::Matrix<double, 6, 1>;

// The base inertia from its 10 dynamic parameters (if `params` has them; none: left as it
// is), forwardKinematics (q, v) and centerOfMass (velocity level): out = (com, vcom, mass) in
// world axes about the base origin; the spatial velocity (local frame, [v; w]) of each joint of
// `joints` into the rows of `joint_v`.
void kinematics(Model &model, Data &data, const Eigen::Ref<const Vec> &params,
                const Eigen::Ref<const Vec> &q, const Eigen::Ref<const Vec> &v,
                const Eigen::Ref<const IntVec> &joints, Eigen::Ref<RowMat> joint_v,
                Eigen::Ref<Vec> out) {
  if (params.size() == 10)
    model.inertias[1] = pin::Inertia::FromDynamicParameters(Eigen::Matrix<double, 10, 1>(params));
  pin::forwardKinematics(model, data, q, v);
  pin::centerOfMass(model, data, pin::VELOCITY, false);
  out.segment<3>(0) = data.com[0];
  out.segment<3>(3) = data.vcom[0];
  out[6] = data.mass[0];
  for (Eigen::Index k = 0; k < joints.size(); ++k)
    joint_v.row(k) = data.v[joints[k]].toVector().transpose();
}

// The free base's acceleration with every other joint's acceleration prescribed in a[6:]:
// gravity set; fext of thrust_joints[k] = (1, 0, 0, 0, 0, 0) thrust[engines[k]], of
// fin_joints[k] = fin_units.row(k) fin_force[k], of the base = wrench (other entries as the
// caller left them); a[:6] = -Ycrb[1]^-1 RNEA(q, v, a with a[:6] = 0, fext)[:6] (CRBA, local).
void base_acceleration(Model &model, Data &data, const Eigen::Ref<const Vec> &q,
                       const Eigen::Ref<const Vec> &v, Eigen::Ref<Vec> a, ForceVector &fext,
                       const Eigen::Ref<const IntVec> &thrust_joints,
                       const Eigen::Ref<const IntVec> &engines, const Eigen::Ref<const Vec> &thrust,
                       const Eigen::Ref<const IntVec> &fin_joints,
                       const Eigen::Ref<const RowMat> &fin_units,
                       const Eigen::Ref<const Vec> &fin_force, const Eigen::Ref<const Vec> &wrench,
                       const Eigen::Ref<const Vec> &gravity) {
  model.gravity.linear(gravity.head<3>());
  for (Eigen::Index k = 0; k < thrust_joints.size(); ++k) {
    Vec6 f = Vec6::Zero();
    f[0] = thrust[engines[k]];
    fext[thrust_joints[k]] = Force(f);
  }
  for (Eigen::Index k = 0; k < fin_joints.size(); ++k)
    fext[fin_joints[k]] = Force(Vec6(fin_units.row(k).transpose())) * fin_force[k];
  fext[1] = Force(Vec6(wrench.head<6>()));
  a.head<6>().setZero();
  const Vec &tau = pin::rnea(model, data, q, v, a, fext);
  pin::crba(model, data, q, pin::Convention::LOCAL);
  const Eigen::Matrix<double, 6, 6> inverse = data.Ycrb[1].inverse();
  const Vec6 base = tau.head<6>();
  a.head<6>() = -(inverse * base);
}

// ccrba (q, v): out = (com (3), linear centroidal momentum (3), mass, the base's rotation
// (9, row-major), the locked inertia about the CoM (9, row-major)), world axes.
void ccrba_values(const Model &model, Data &data, const Eigen::Ref<const Vec> &q,
                  const Eigen::Ref<const Vec> &v, Eigen::Ref<Vec> out) {
  pin::ccrba(model, data, q, v);
  out.segment<3>(0) = data.com[0];
  out.segment<3>(3) = data.hg.linear();
  out[6] = data.Ig.mass();
  const Eigen::Matrix3d &R = data.oMi[1].rotation();
  const Eigen::Matrix3d I = data.Ig.inertia().matrix();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      out[7 + 3 * i + j] = R(i, j);
      out[16 + 3 * i + j] = I(i, j);
    }
}

// The outputs' Pinocchio quantities at a solved state (q, v, a, fext): RNEA -> tau (joint
// torques, the hinge moments), centerOfMass (acceleration level) and ccrba. out = (centroidal's
// 25 values, the CoM acceleration (3), the mass summed by centerOfMass, the angular centroidal
// momentum (3), tau (nv)), world axes.
void outputs(const Model &model, Data &data, const Eigen::Ref<const Vec> &q,
             const Eigen::Ref<const Vec> &v, const Eigen::Ref<const Vec> &a,
             const ForceVector &fext, Eigen::Ref<Vec> out) {
  const Eigen::Index nv = model.nv;
  out.segment(32, nv) = pin::rnea(model, data, q, v, a, fext);
  pin::centerOfMass(model, data, q, v, a, false);
  out.segment<3>(25) = data.acom[0];
  out[28] = data.mass[0];
  ccrba_values(model, data, q, v, out);
  out.segment<3>(29) = data.hg.angular();
}

// The base inertia from its 10 dynamic parameters (if `params` has them), then ccrba_values.
void centroidal(Model &model, Data &data, const Eigen::Ref<const Vec> &params,
                const Eigen::Ref<const Vec> &q, const Eigen::Ref<const Vec> &v,
                Eigen::Ref<Vec> out) {
  if (params.size() == 10)
    model.inertias[1] = pin::Inertia::FromDynamicParameters(Eigen::Matrix<double, 10, 1>(params));
  ccrba_values(model, data, q, v, out);
}

// A whole right-hand side of a rigid vehicle in one call: the tank callback (base inertia),
// kinematics, the force callback (r2m2_pin.native.callbacks) and base_acceleration, on arrays
// the caller owns and registers once by address (they must outlive this object).
class NativeRhs {
 public:
  using TanksFn = void (*)(double *, double *, const double *, double *, double *, double *,
                           int64_t *);
  using ForcesFn = void (*)(double, double *, int64_t *, int64_t *, int64_t *, const double *,
                            const double *, const double *, double *, double *, double *,
                            const double *, double *, double *, double *, double *, double *,
                            double *, int64_t *);
  // the stage callbacks write some of their arrays: all are passed as plain pointers
  using StageFn = void (*)(double, int64_t, int64_t, double *, double *, double *, double *,
                           double *, double *, double *, double *);
  using FinishFn = void (*)(double, int64_t, int64_t, double *, double *, double *, double *,
                            double *, double *, double *, double *, double *, double *,
                            double *, double *, double *, double *, double *, double *,
                            double *, double *);

  // `addresses`: tanks and forces callbacks, then the arrays params_dry, tank_table,
  // tank_masses, params, tank_states, floats, ints, layout, sizes, kin, fin_v, wind, sc,
  // engines_out, fins_out, a, xdot, dims; then the RKMK4 callbacks stage, next_stage, finish.
  NativeRhs(bp::list addresses, const Eigen::Ref<const IntVec> &fin_joints,
            const Eigen::Ref<const RowMat> &fin_units, const Eigen::Ref<const IntVec> &thrust_joints,
            const Eigen::Ref<const IntVec> &thrust_engines)
      : fin_joints_(fin_joints), fin_units_(fin_units), thrust_joints_(thrust_joints),
        thrust_engines_(thrust_engines) {
    std::vector<uintptr_t> p;
    for (bp::ssize_t i = 0; i < bp::len(addresses); ++i)
      p.push_back(bp::extract<uintptr_t>(addresses[i]));
    if (p.size() != 23) throw std::invalid_argument("NativeRhs: 23 addresses expected");
    tanks_ = reinterpret_cast<TanksFn>(p[0]);
    forces_ = reinterpret_cast<ForcesFn>(p[1]);
    auto d = [&](int i) { return reinterpret_cast<double *>(p[i]); };
    auto n = [&](int i) { return reinterpret_cast<int64_t *>(p[i]); };
    params_dry_ = d(2), tank_table_ = d(3), tank_masses_ = d(4), params_ = d(5);
    tank_states_ = d(6), floats_ = d(7), ints_ = n(8), layout_ = n(9), sizes_ = n(10);
    kin_ = d(11), fin_v_ = d(12), wind_ = d(13), sc_ = d(14), engines_ = d(15);
    fins_ = d(16), a_ = d(17), xdot_ = d(18), dims_ = n(19);
    stage_ = reinterpret_cast<StageFn>(p[20]);
    next_stage_ = reinterpret_cast<StageFn>(p[21]);
    finish_ = reinterpret_cast<FinishFn>(p[22]);
  }

  // One RKMK4 step of size h from (q, v, x) under `held`, as r2m2_pin.integrator.rkmk4_step
  // makes it (the same stage algebra, as callbacks; Pinocchio's integrate on the manifold):
  // the new state into q_new, v_new, x_new.
  void rk4_step(Model &model, Data &data, ForceVector &fext, double t, double h,
                const Eigen::Ref<const Vec> &q, Eigen::Ref<Vec> q_local,
                const Eigen::Ref<const Vec> &v, const Eigen::Ref<const Vec> &x,
                const Eigen::Ref<const Vec> &held, Eigen::Ref<Vec> q_new, Eigen::Ref<Vec> v_new,
                Eigen::Ref<Vec> x_new) {
    const int64_t nv = model.nv, nx = dims_[5];
    if (a1_.size() != nv || x1_.size() != nx) {
      for (Vec *w : {&a1_, &a2_, &a3_, &a4_, &xi_, &v_s_, &k2_, &k3_, &k4_, &step_})
        w->resize(nv);
      for (Vec *w : {&x1_, &x2_, &x3_, &x4_, &x_s_}) w->resize(nx);
    }
    const Eigen::Map<const Vec> a(a_, nv), xd(xdot_, nx);
    double *v0 = const_cast<double *>(v.data()), *x0 = const_cast<double *>(x.data());
    evaluate(model, data, fext, t, q, q_local, v, x, held);
    a1_ = a, x1_ = xd;
    stage_(0.5 * h, nv, nx, v0, v0, a1_.data(), x0, x1_.data(), xi_.data(), v_s_.data(),
           x_s_.data());
    Vec q_s = pin::integrate(model, q, xi_);
    evaluate(model, data, fext, t + 0.5 * h, q_s, q_local, v_s_, x_s_, held);
    a2_ = a, x2_ = xd;
    next_stage_(0.5 * h, nv, nx, xi_.data(), v_s_.data(), k2_.data(), v0, a2_.data(), x0,
                x2_.data(), x_s_.data());
    q_s = pin::integrate(model, q, xi_);
    evaluate(model, data, fext, t + 0.5 * h, q_s, q_local, v_s_, x_s_, held);
    a3_ = a, x3_ = xd;
    next_stage_(h, nv, nx, xi_.data(), v_s_.data(), k3_.data(), v0, a3_.data(), x0, x3_.data(),
                x_s_.data());
    q_s = pin::integrate(model, q, xi_);
    evaluate(model, data, fext, t + h, q_s, q_local, v_s_, x_s_, held);
    a4_ = a, x4_ = xd;
    finish_(h / 6.0, nv, nx, xi_.data(), v_s_.data(), k2_.data(), k3_.data(), k4_.data(), v0,
            a1_.data(), a2_.data(), a3_.data(), a4_.data(), x0, x1_.data(), x2_.data(),
            x3_.data(), x4_.data(), step_.data(), v_new.data(), x_new.data());
    q_new = pin::integrate(model, q, step_);
  }

  // (q, v, x) under the held inputs `held`: Pinocchio's base at the origin in `q_local`
  // (q_local[3:] = q[3:]); the joint accelerations into the registered `a`, the extra-state
  // derivative into `xdot`, the kernel's outputs into its registered buffers, fext set.
  void evaluate(Model &model, Data &data, ForceVector &fext, double t,
                const Eigen::Ref<const Vec> &q, Eigen::Ref<Vec> q_local,
                const Eigen::Ref<const Vec> &v, const Eigen::Ref<const Vec> &x,
                const Eigen::Ref<const Vec> &held) {
    const Eigen::Index nq = model.nq, nv = model.nv;
    q_local.tail(nq - 3) = q.tail(nq - 3);
    tanks_(params_dry_, tank_table_, x.data(), tank_masses_, params_, tank_states_, dims_);
    const Eigen::Index nf = fin_joints_.size(), ne = dims_[6];
    Eigen::Map<RowMat> fin_v(fin_v_, nf, 6);
    kinematics(model, data, Eigen::Map<const Vec>(params_, 10), q_local, v, fin_joints_, fin_v,
               Eigen::Map<Vec>(kin_, 7));
    std::fill(xdot_, xdot_ + dims_[5], 0.0);  // dims[nx]
    forces_(t, floats_, ints_, layout_, sizes_, q.data(), v.data(), x.data(), kin_, fin_v_, wind_,
            held.data(), tank_states_, sc_, engines_, fins_, a_, xdot_, dims_);
    // fins_out[0] the fin forces, engines_out[0] the applied thrust, sc[WRENCH], sc[GRAVITY]
    base_acceleration(model, data, q_local, v, Eigen::Map<Vec>(a_, nv), fext, thrust_joints_,
                      thrust_engines_, Eigen::Map<const Vec>(engines_, ne), fin_joints_,
                      fin_units_, Eigen::Map<const Vec>(fins_, nf), Eigen::Map<const Vec>(sc_, 6),
                      Eigen::Map<const Vec>(sc_ + 6, 3));
  }

 private:
  TanksFn tanks_;
  ForcesFn forces_;
  StageFn stage_, next_stage_;
  FinishFn finish_;
  Vec a1_, a2_, a3_, a4_, x1_, x2_, x3_, x4_, xi_, v_s_, x_s_, k2_, k3_, k4_, step_;
  double *params_dry_, *tank_table_, *tank_masses_, *params_, *tank_states_, *floats_;
  int64_t *ints_, *layout_, *sizes_, *dims_;
  double *kin_, *fin_v_, *wind_, *sc_, *engines_, *fins_, *a_, *xdot_;
  IntVec fin_joints_;
  RowMat fin_units_;
  IntVec thrust_joints_, thrust_engines_;
};

BOOST_PYTHON_MODULE(MODULE_NAME) {
  eigenpy::enableEigenPy();
  bp::import("pinocchio");
  bp::def("kinematics", &kinematics);
  bp::def("base_acceleration", &base_acceleration);
  bp::def("centroidal", &centroidal);
  bp::def("outputs", &outputs);
  bp::class_<NativeRhs, boost::noncopyable>(
      "NativeRhs", bp::init<bp::list, const Eigen::Ref<const IntVec> &,
                            const Eigen::Ref<const RowMat> &, const Eigen::Ref<const IntVec> &,
                            const Eigen::Ref<const IntVec> &>())
      .def("evaluate", &NativeRhs::evaluate)
      .def("rk4_step", &NativeRhs::rk4_step);
}
