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
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/rnea.hpp>

#include <boost/python.hpp>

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

BOOST_PYTHON_MODULE(MODULE_NAME) {
  eigenpy::enableEigenPy();
  bp::import("pinocchio");
  bp::def("kinematics", &kinematics);
  bp::def("base_acceleration", &base_acceleration);
  bp::def("centroidal", &centroidal);
  bp::def("outputs", &outputs);
}
