// The model rebuilt from its description (wbc/_compiled.py's export_model hands over a
// ModelSpec, one JointSpec per joint): the reduced joint collection, the model's types,
// build_model and total_mass. No URDF parsing here.
#pragma once

#include <pinocchio/multibody.hpp>

#include "common.hpp"

#include <string>
#include <vector>

namespace pinocchio {
// The joints a model description can name, those Pinocchio's URDF parser makes and a root:
// R{X,Y,Z}, P{X,Y,Z}, the unaligned revolute and prismatic, the unbounded (continuous)
// revolute RUB{X,Y,Z}, the free-flyer (a humanoid's base: talos, g1, solo12), and a composite
// of the 1-DoF ones (the jumper's planar base). Mimic is in the variant only because
// Pinocchio's algorithms query it by type.
template <typename _Scalar, int _Options>
struct JumperJointCollectionTpl {
  typedef _Scalar Scalar;
  static constexpr int Options = _Options;
  typedef JointModelRevoluteTpl<Scalar, Options, 0> JointModelRX;
  typedef JointModelRevoluteTpl<Scalar, Options, 1> JointModelRY;
  typedef JointModelRevoluteTpl<Scalar, Options, 2> JointModelRZ;
  typedef JointModelPrismaticTpl<Scalar, Options, 0> JointModelPX;
  typedef JointModelPrismaticTpl<Scalar, Options, 1> JointModelPY;
  typedef JointModelPrismaticTpl<Scalar, Options, 2> JointModelPZ;
  typedef JointModelRevoluteUnalignedTpl<Scalar, Options> JointModelRevoluteUnaligned;
  typedef JointModelPrismaticUnalignedTpl<Scalar, Options> JointModelPrismaticUnaligned;
  typedef JointModelRevoluteUnboundedTpl<Scalar, Options, 0> JointModelRUBX;
  typedef JointModelRevoluteUnboundedTpl<Scalar, Options, 1> JointModelRUBY;
  typedef JointModelRevoluteUnboundedTpl<Scalar, Options, 2> JointModelRUBZ;
  typedef JointModelFreeFlyerTpl<Scalar, Options> JointModelFreeFlyer;
  typedef JointModelCompositeTpl<Scalar, Options, JumperJointCollectionTpl> JointModelComposite;
  typedef JointModelMimicTpl<Scalar, Options, JumperJointCollectionTpl> JointModelMimic;
  typedef boost::variant<JointModelRX, JointModelRY, JointModelRZ, JointModelPX, JointModelPY,
                         JointModelPZ, JointModelRevoluteUnaligned, JointModelPrismaticUnaligned,
                         JointModelRUBX, JointModelRUBY, JointModelRUBZ, JointModelFreeFlyer,
                         boost::recursive_wrapper<JointModelComposite>,
                         boost::recursive_wrapper<JointModelMimic>>
      JointModelVariant;
  typedef JointDataRevoluteTpl<Scalar, Options, 0> JointDataRX;
  typedef JointDataRevoluteTpl<Scalar, Options, 1> JointDataRY;
  typedef JointDataRevoluteTpl<Scalar, Options, 2> JointDataRZ;
  typedef JointDataPrismaticTpl<Scalar, Options, 0> JointDataPX;
  typedef JointDataPrismaticTpl<Scalar, Options, 1> JointDataPY;
  typedef JointDataPrismaticTpl<Scalar, Options, 2> JointDataPZ;
  typedef JointDataRevoluteUnalignedTpl<Scalar, Options> JointDataRevoluteUnaligned;
  typedef JointDataPrismaticUnalignedTpl<Scalar, Options> JointDataPrismaticUnaligned;
  typedef JointDataRevoluteUnboundedTpl<Scalar, Options, 0> JointDataRUBX;
  typedef JointDataRevoluteUnboundedTpl<Scalar, Options, 1> JointDataRUBY;
  typedef JointDataRevoluteUnboundedTpl<Scalar, Options, 2> JointDataRUBZ;
  typedef JointDataFreeFlyerTpl<Scalar, Options> JointDataFreeFlyer;
  typedef JointDataCompositeTpl<Scalar, Options, JumperJointCollectionTpl> JointDataComposite;
  typedef JointDataMimicTpl<Scalar, Options, JumperJointCollectionTpl> JointDataMimic;
  typedef boost::variant<JointDataRX, JointDataRY, JointDataRZ, JointDataPX, JointDataPY,
                         JointDataPZ, JointDataRevoluteUnaligned, JointDataPrismaticUnaligned,
                         JointDataRUBX, JointDataRUBY, JointDataRUBZ, JointDataFreeFlyer,
                         boost::recursive_wrapper<JointDataComposite>,
                         boost::recursive_wrapper<JointDataMimic>>
      JointDataVariant;
};
}  // namespace pinocchio

namespace {

using JC = pinocchio::JumperJointCollectionTpl<double, 0>;
using Model = pinocchio::ModelTpl<double, 0, pinocchio::JumperJointCollectionTpl>;
using Data = pinocchio::DataTpl<double, 0, pinocchio::JumperJointCollectionTpl>;
using JointModel = pinocchio::JointModelTpl<double, 0, pinocchio::JumperJointCollectionTpl>;
using SE3 = pinocchio::SE3Tpl<double, 0>;
using Inertia = pinocchio::InertiaTpl<double, 0>;

SE3 se3_from(const Eigen::Matrix4d &T) {
  return SE3(Eigen::Matrix3d(T.topLeftCorner<3, 3>()), Eigen::Vector3d(T.topRightCorner<3, 1>()));
}

// a 1-DoF joint by its Pinocchio short name (axis: of an unaligned one)
template <typename F>
void with_simple_joint(const std::string &type, const Eigen::Vector3d &axis, F &&f) {
  if (type == "JointModelRevoluteUnaligned") return f(JC::JointModelRevoluteUnaligned(axis));
  if (type == "JointModelPrismaticUnaligned") return f(JC::JointModelPrismaticUnaligned(axis));
  if (type == "JointModelRUBX") return f(JC::JointModelRUBX());
  if (type == "JointModelRUBY") return f(JC::JointModelRUBY());
  if (type == "JointModelRUBZ") return f(JC::JointModelRUBZ());
  if (type == "JointModelRX") return f(JC::JointModelRX());
  if (type == "JointModelRY") return f(JC::JointModelRY());
  if (type == "JointModelRZ") return f(JC::JointModelRZ());
  if (type == "JointModelPX") return f(JC::JointModelPX());
  if (type == "JointModelPY") return f(JC::JointModelPY());
  if (type == "JointModelPZ") return f(JC::JointModelPZ());
  throw std::invalid_argument("unsupported joint type " + type);
}

bool constant_subspace(const std::string &type) { return type != "JointModelComposite"; }

// The model description of wbc/_compiled.py's export_model: one JointSpec per joint.
struct SubJointSpec {
  std::string type;
  Eigen::Matrix4d placement = Eigen::Matrix4d::Identity();
  Eigen::Vector3d axis = Eigen::Vector3d::Zero();  // an unaligned joint's
};

struct JointSpec {
  int parent = 0;
  std::string type;
  Eigen::Matrix4d placement = Eigen::Matrix4d::Identity();
  double mass = 0.0;
  Eigen::Vector3d lever = Eigen::Vector3d::Zero();
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();
  std::string name;
  std::vector<SubJointSpec> subjoints;  // the joints of a composite, in order
  Eigen::Vector3d axis = Eigen::Vector3d::Zero();  // an unaligned joint's
};

struct ModelSpec {
  std::vector<JointSpec> joints;
  Eigen::Vector3d gravity = Eigen::Vector3d::Zero();
  Vec armature;
};

Model build_model(const ModelSpec &spec, bool &drift_from_dag) {
  Model model;
  drift_from_dag = true;
  for (const auto &j : spec.joints) {
    if (j.parent < 0 || j.parent >= int(model.njoints))
      throw std::invalid_argument("joint " + j.name + ": parent out of range");
    pinocchio::JointIndex id = 0;
    const SE3 placement = se3_from(j.placement);
    if (j.type == "JointModelComposite") {
      JC::JointModelComposite composite;
      for (const auto &sub : j.subjoints)
        with_simple_joint(sub.type, sub.axis, [&](const auto &jm) {
          composite.addJoint(jm, se3_from(sub.placement));
        });
      if (composite.joints.empty())
        throw std::invalid_argument("joint " + j.name + ": empty composite");
      id = model.addJoint(pinocchio::JointIndex(j.parent), JointModel(composite), placement,
                          j.name);
    } else if (j.type == "JointModelFreeFlyer") {
      id = model.addJoint(pinocchio::JointIndex(j.parent), JointModel(JC::JointModelFreeFlyer()),
                          placement, j.name);
    } else {
      with_simple_joint(j.type, j.axis, [&](const auto &jm) {
        id = model.addJoint(pinocchio::JointIndex(j.parent), JointModel(jm), placement, j.name);
      });
    }
    drift_from_dag = drift_from_dag && constant_subspace(j.type);
    model.inertias[id] = Inertia(j.mass, j.lever, j.inertia);
  }
  model.gravity.linear(spec.gravity);
  if (spec.armature.size() != model.nv) throw std::invalid_argument("armature: size nv expected");
  model.armature = spec.armature;
  return model;
}

double total_mass(const Model &model) {
  double m = 0.0;
  for (pinocchio::JointIndex i = 1; i < pinocchio::JointIndex(model.njoints); ++i)
    m += model.inertias[i].mass();
  return m;
}

}  // namespace
