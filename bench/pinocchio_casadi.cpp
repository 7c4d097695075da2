// The strongest peer of generated code: Pinocchio's own algorithms run once on casadi::SX
// ("Pinocchio-CasADi"), for bench/peer.py.
//
//   pinocchio_casadi MODEL_FILE OUT_DIR
//
// MODEL_FILE is the file bench/run.py writes for bench/pinocchio_native.cpp (gravity, joints with
// parent, type, axis, placement, inertia and armature, frames, tip frame, states; the states are
// not used here). The model is rebuilt with the same joint types, cast to Scalar = casadi::SX and
// every algorithm is evaluated on symbolic inputs; each result is saved as a serialized
// casadi::Function OUT_DIR/<name>.casadi, called peer_<name>:
//   M                 crba (LOCAL convention), upper triangle mirrored     inputs q
//   C                 computeCoriolisMatrix                                  q, qd
//   G                 computeGeneralizedGravity                              q
//   J                 computeFrameJacobian at the tip, LOCAL_WORLD_ALIGNED  q
//   Jdot              computeJointJacobiansTimeVariation, then
//                     getFrameJacobianTimeVariation (LOCAL_WORLD_ALIGNED)    q, qd
//   inverse_dynamics  rnea                                                   q, qd, qdd
//   forward_dynamics  aba (LOCAL convention)                                 q, qd, tau
// q has Pinocchio's nq entries (cos/sin pairs for unbounded joints).
#include <pinocchio/autodiff/casadi.hpp>
#include <pinocchio/multibody.hpp>
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <casadi/casadi.hpp>

#include <fstream>
#include <iostream>
#include <stdexcept>
#include <string>
#include <vector>

using pinocchio::SE3;
typedef ::casadi::SX SX;
typedef pinocchio::ModelTpl<SX> SymModel;
typedef pinocchio::DataTpl<SX> SymData;

namespace {

void word(std::istream &in, const char *expected) {
  std::string got;
  if (!(in >> got) || got != expected)
    throw std::runtime_error(std::string("model file: '") + expected + "' expected, read '" + got + "'");
}

double number(std::istream &in) {
  double x;
  if (!(in >> x)) throw std::runtime_error("model file: a number expected");
  return x;
}

Eigen::Vector3d vector3(std::istream &in) {
  Eigen::Vector3d v;
  for (int i = 0; i < 3; ++i) v(i) = number(in);
  return v;
}

Eigen::Matrix3d matrix3(std::istream &in) {  // row by row
  Eigen::Matrix3d m;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) m(i, j) = number(in);
  return m;
}

pinocchio::JointModel joint_of(const std::string &type, const Eigen::Vector3d &axis) {
  using namespace pinocchio;
  if (type == "RX") return JointModelRX();
  if (type == "RY") return JointModelRY();
  if (type == "RZ") return JointModelRZ();
  if (type == "PX") return JointModelPX();
  if (type == "PY") return JointModelPY();
  if (type == "PZ") return JointModelPZ();
  if (type == "RUBX") return JointModelRUBX();
  if (type == "RUBY") return JointModelRUBY();
  if (type == "RUBZ") return JointModelRUBZ();
  if (type == "RevoluteUnaligned") return JointModelRevoluteUnaligned(axis);
  if (type == "RevoluteUnboundedUnaligned") return JointModelRevoluteUnboundedUnaligned(axis);
  if (type == "PrismaticUnaligned") return JointModelPrismaticUnaligned(axis);
  throw std::runtime_error("model file: joint type " + type + " is not supported");
}

// The model and the index of its tip frame.
pinocchio::Model read_model(const std::string &path, pinocchio::FrameIndex &tip) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path);
  pinocchio::Model model;
  word(in, "joints");
  const int njoints = int(number(in));
  word(in, "gravity");
  model.gravity.linear(vector3(in));
  model.gravity.angular(Eigen::Vector3d::Zero());
  std::vector<double> armature;
  for (int j = 1; j < njoints; ++j) {
    word(in, "joint");
    const int parent = int(number(in));
    std::string type;
    in >> type;
    const Eigen::Vector3d axis = vector3(in);
    const Eigen::Matrix3d R = matrix3(in);
    const Eigen::Vector3d p = vector3(in);
    const double mass = number(in);
    const Eigen::Vector3d com = vector3(in);
    const Eigen::Matrix3d I = matrix3(in);
    armature.push_back(number(in));
    const auto id = model.addJoint(pinocchio::JointIndex(parent), joint_of(type, axis), SE3(R, p),
                                   "j" + std::to_string(j));
    model.appendBodyToJoint(id, pinocchio::Inertia(mass, com, I), SE3::Identity());
  }
  for (int k = 0; k < model.nv; ++k) model.armature[k] = armature.at(size_t(k));
  word(in, "frames");
  const int nframes = int(number(in));
  std::vector<pinocchio::FrameIndex> ids(1, 0);
  for (int f = 1; f < nframes; ++f) {
    word(in, "frame");
    const int parent = int(number(in));
    const Eigen::Matrix3d R = matrix3(in);
    const Eigen::Vector3d p = vector3(in);
    ids.push_back(model.addFrame(pinocchio::Frame("f" + std::to_string(f), pinocchio::JointIndex(parent),
                                                  SE3(R, p), pinocchio::OP_FRAME)));
  }
  word(in, "tip");
  tip = ids.at(size_t(number(in)));
  return model;
}

template <typename Matrix>
void save(const std::string &dir, const std::string &name, const std::vector<SX> &inputs,
          const std::vector<std::string> &input_names, const Matrix &value) {
  SX out(value.rows(), value.cols());
  pinocchio::casadi::copy(value, out);
  ::casadi::Function f("peer_" + name, inputs, {SX::densify(out)}, input_names, {name});
  f.save(dir + "/" + name + ".casadi");
}

}  // namespace

int main(int argc, char **argv) {
  if (argc != 3) {
    std::cerr << "usage: " << argv[0] << " MODEL_FILE OUT_DIR\n";
    return 2;
  }
  try {
    pinocchio::FrameIndex tip = 0;
    const pinocchio::Model model = read_model(argv[1], tip);
    const std::string dir = argv[2];
    const SymModel m = model.cast<SX>();
    const SX q = SX::sym("q", model.nq), qd = SX::sym("qd", model.nv);
    const SX qdd = SX::sym("qdd", model.nv), tau = SX::sym("tau", model.nv);
    SymModel::ConfigVectorType Q(model.nq);
    SymModel::TangentVectorType V(model.nv), A(model.nv), T(model.nv);
    for (int i = 0; i < model.nq; ++i) Q[i] = q(i);
    for (int i = 0; i < model.nv; ++i) {
      V[i] = qd(i);
      A[i] = qdd(i);
      T[i] = tau(i);
    }
    const auto lwa = pinocchio::LOCAL_WORLD_ALIGNED;
    {
      SymData d(m);
      pinocchio::crba(m, d, Q, pinocchio::Convention::LOCAL);
      d.M.triangularView<Eigen::StrictlyLower>() = d.M.transpose().triangularView<Eigen::StrictlyLower>();
      save(dir, "M", {q}, {"q"}, d.M);
    }
    {
      SymData d(m);
      pinocchio::computeCoriolisMatrix(m, d, Q, V);
      save(dir, "C", {q, qd}, {"q", "qd"}, d.C);
    }
    {
      SymData d(m);
      pinocchio::computeGeneralizedGravity(m, d, Q);
      save(dir, "G", {q}, {"q"}, d.g);
    }
    {
      SymData d(m);
      SymData::Matrix6x J = SymData::Matrix6x::Zero(6, model.nv);
      pinocchio::computeFrameJacobian(m, d, Q, tip, lwa, J);
      save(dir, "J", {q}, {"q"}, J);
    }
    {
      SymData d(m);
      SymData::Matrix6x dJ = SymData::Matrix6x::Zero(6, model.nv);
      pinocchio::computeJointJacobiansTimeVariation(m, d, Q, V);
      pinocchio::getFrameJacobianTimeVariation(m, d, tip, lwa, dJ);
      save(dir, "Jdot", {q, qd}, {"q", "qd"}, dJ);
    }
    {
      SymData d(m);
      pinocchio::rnea(m, d, Q, V, A);
      save(dir, "inverse_dynamics", {q, qd, qdd}, {"q", "qd", "qdd"}, d.tau);
    }
    {
      SymData d(m);
      pinocchio::aba(m, d, Q, V, T, pinocchio::Convention::LOCAL);
      save(dir, "forward_dynamics", {q, qd, tau}, {"q", "qd", "tau"}, d.ddq);
    }
  } catch (const std::exception &e) {
    std::cerr << "pinocchio_casadi: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
