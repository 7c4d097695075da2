// The model file bench/run.py writes (write_pin_model), read by both Pinocchio harnesses of
// bench/ (pinocchio_native.cpp and pinocchio_casadi.cpp):
//
//   joints N  gravity gx gy gz
//   joint PARENT TYPE ax ay az  R (3x3, row by row)  p (3)  mass  com (3)  I (3x3)  armature
//   ...                                              (N - 1 joints; joint 0 is the universe)
//   frames F  frame PARENT R p  ...  tip T
//   states S  q qd qdd  ...                          (read by the caller, after read_model)
//
// The model is rebuilt with the same joint types as the Python pin.Model, so the algorithms run
// the same code paths.
#ifndef BENCH_PIN_MODEL_FILE_HPP
#define BENCH_PIN_MODEL_FILE_HPP

#include <istream>
#include <stdexcept>
#include <string>
#include <vector>

#include "pinocchio/multibody.hpp"

namespace bench_model {

inline void word(std::istream &in, const char *expected) {
  std::string got;
  if (!(in >> got) || got != expected)
    throw std::runtime_error(std::string("model file: '") + expected + "' expected, read '" + got + "'");
}

inline double number(std::istream &in) {
  double x;
  if (!(in >> x)) throw std::runtime_error("model file: a number expected");
  return x;
}

inline Eigen::Vector3d vector3(std::istream &in) {
  Eigen::Vector3d v;
  for (int i = 0; i < 3; ++i) v(i) = number(in);
  return v;
}

inline Eigen::Matrix3d matrix3(std::istream &in) {  // row by row
  Eigen::Matrix3d m;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) m(i, j) = number(in);
  return m;
}

inline pinocchio::JointModel joint_of(const std::string &type, const Eigen::Vector3d &axis) {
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

// The model of ``in`` up to its tip frame, and the index of that frame in the model; the stream
// is left after the tip's line (the states follow).
inline pinocchio::Model read_model(std::istream &in, pinocchio::FrameIndex &tip) {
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
    const auto id = model.addJoint(pinocchio::JointIndex(parent), joint_of(type, axis),
                                   pinocchio::SE3(R, p), "joint" + std::to_string(j));
    model.appendBodyToJoint(id, pinocchio::Inertia(mass, com, I), pinocchio::SE3::Identity());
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
    ids.push_back(model.addFrame(pinocchio::Frame("frame" + std::to_string(f), pinocchio::JointIndex(parent),
                                                  pinocchio::SE3(R, p), pinocchio::OP_FRAME)));
  }
  word(in, "tip");
  tip = ids.at(size_t(number(in)));
  return model;
}

}  // namespace bench_model

#endif
