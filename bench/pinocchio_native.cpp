// Native timing of Pinocchio on the model the oracle builds (tests/oracle.py), for bench/run.py.
//
//   pinocchio_native MODEL_FILE REPEATS
//
// MODEL_FILE (written by bench/run.py from the Python pin.Model) lists gravity, every joint
// (parent, type, axis, placement, inertia, armature), every frame, the tip frame and a set of
// states. The model is rebuilt here with the same joint types, so the algorithms run the same
// code paths as from Python. Output lines:
//   check NAME v0 v1 ...        results at the first state (run.py compares them with Python)
//   time NAME median_ns min_ns  per call, over REPEATS samples of PASSES passes through all states
// Pinocchio is used header-only (no explicit-instantiation library), compiled by run.py.
#include <algorithm>
#include <cstdio>
#include <fstream>
#include <functional>
#include <iostream>
#include <stdexcept>
#include <string>
#include <time.h>
#include <vector>

#include "pinocchio/multibody.hpp"
#include "pinocchio/algorithm/aba.hpp"
#include "pinocchio/algorithm/crba.hpp"
#include "pinocchio/algorithm/frames.hpp"
#include "pinocchio/algorithm/jacobian.hpp"
#include "pinocchio/algorithm/kinematics.hpp"
#include "pinocchio/algorithm/regressor.hpp"
#include "pinocchio/algorithm/rnea.hpp"

using namespace pinocchio;

// The thread's CPU time: other load on the machine does not inflate it (as in harness.c).
static double now_ns() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) * 1e9 + double(ts.tv_nsec);
}

// Median cost of one pair of clock readings [ns].
static double clock_overhead() {
  std::vector<double> samples(101);
  for (auto & x : samples) {
    const double t0 = now_ns();
    x = now_ns() - t0;
  }
  std::sort(samples.begin(), samples.end());
  return samples[50];
}

static const int PASSES = 4;

static JointModel make_joint(const std::string & type, const Eigen::Vector3d & axis) {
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
  throw std::runtime_error("unsupported joint type " + type);
}

static SE3 read_se3(std::istream & in) {
  Eigen::Matrix3d R;
  Eigen::Vector3d t;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) in >> R(i, j);
  in >> t(0) >> t(1) >> t(2);
  return SE3(R, t);
}

static void expect(std::istream & in, const std::string & word) {
  std::string got;
  in >> got;
  if (got != word) throw std::runtime_error("model file: expected '" + word + "', got '" + got + "'");
}

static void print_check(const std::string & name, const Eigen::MatrixXd & m) {
  std::printf("check %s", name.c_str());
  for (Eigen::Index i = 0; i < m.rows(); ++i)  // row by row, as numpy's ravel
    for (Eigen::Index j = 0; j < m.cols(); ++j) std::printf(" %.17g", m(i, j));
  std::printf("\n");
}

int main(int argc, char ** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s MODEL_FILE REPEATS\n", argv[0]);
    return 2;
  }
  try {
    std::ifstream in(argv[1]);
    const int repeats = std::stoi(argv[2]);
    int njoints, nframes, tip, nstates;
    expect(in, "joints");
    in >> njoints;
    Model model;
    expect(in, "gravity");
    Eigen::Vector3d g;
    in >> g(0) >> g(1) >> g(2);
    model.gravity.linear(g);
    model.gravity.angular(Eigen::Vector3d::Zero());
    std::vector<double> armature;
    for (int j = 1; j < njoints; ++j) {
      int parent;
      std::string type;
      Eigen::Vector3d axis, com;
      Eigen::Matrix3d I;
      double mass, arm;
      expect(in, "joint");
      in >> parent >> type >> axis(0) >> axis(1) >> axis(2);
      SE3 placement = read_se3(in);
      in >> mass >> com(0) >> com(1) >> com(2);
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) in >> I(a, b);
      in >> arm;
      JointIndex id = model.addJoint(JointIndex(parent), make_joint(type, axis), placement,
                                     "joint" + std::to_string(j));
      model.appendBodyToJoint(id, Inertia(mass, com, I), SE3::Identity());
      armature.push_back(arm);
    }
    for (int k = 0; k < model.nv; ++k) model.armature[k] = armature[size_t(k)];
    expect(in, "frames");
    in >> nframes;
    for (int f = 1; f < nframes; ++f) {
      int parent;
      expect(in, "frame");
      in >> parent;
      SE3 placement = read_se3(in);
      model.addFrame(Frame("frame" + std::to_string(f), JointIndex(parent), placement, OP_FRAME));
    }
    expect(in, "tip");
    in >> tip;
    expect(in, "states");
    in >> nstates;
    std::vector<Eigen::VectorXd> qs, vs, as;
    for (int s = 0; s < nstates; ++s) {
      Eigen::VectorXd q(model.nq), v(model.nv), a(model.nv);
      for (int i = 0; i < model.nq; ++i) in >> q(i);
      for (int i = 0; i < model.nv; ++i) in >> v(i);
      for (int i = 0; i < model.nv; ++i) in >> a(i);
      qs.push_back(q);
      vs.push_back(v);
      as.push_back(a);
    }
    if (!in) throw std::runtime_error("model file truncated");
    Data data(model);
    const FrameIndex fid = FrameIndex(tip);
    Data::Matrix6x J(6, model.nv), dJ(6, model.nv);

    using Call = std::function<void(int)>;
    std::vector<std::pair<std::string, Call>> calls = {
      {"crba", [&](int s) { crba(model, data, qs[s]); }},
      {"computeCoriolisMatrix", [&](int s) { computeCoriolisMatrix(model, data, qs[s], vs[s]); }},
      {"computeGeneralizedGravity", [&](int s) { computeGeneralizedGravity(model, data, qs[s]); }},
      {"computeFrameJacobian", [&](int s) {
         J.setZero();
         computeFrameJacobian(model, data, qs[s], fid, LOCAL_WORLD_ALIGNED, J);
       }},
      {"computeJointJacobians+getFrameJacobian", [&](int s) {
         computeJointJacobians(model, data, qs[s]);
         J.setZero();
         getFrameJacobian(model, data, fid, LOCAL_WORLD_ALIGNED, J);
       }},
      {"computeJointJacobiansTimeVariation+getFrameJacobianTimeVariation", [&](int s) {
         computeJointJacobiansTimeVariation(model, data, qs[s], vs[s]);
         dJ.setZero();
         getFrameJacobianTimeVariation(model, data, fid, LOCAL_WORLD_ALIGNED, dJ);
       }},
      {"framesForwardKinematics", [&](int s) { framesForwardKinematics(model, data, qs[s]); }},
      {"rnea", [&](int s) { rnea(model, data, qs[s], vs[s], as[s]); }},
      {"nonLinearEffects", [&](int s) { nonLinearEffects(model, data, qs[s], vs[s]); }},
      {"aba", [&](int s) { aba(model, data, qs[s], vs[s], as[s]); }},
      {"computeJointTorqueRegressor", [&](int s) {
         computeJointTorqueRegressor(model, data, qs[s], vs[s], as[s]);
       }},
    };

    // Results at the first state, for run.py to compare with Python's Pinocchio.
    crba(model, data, qs[0]);
    print_check("crba", data.M);
    print_check("computeCoriolisMatrix", computeCoriolisMatrix(model, data, qs[0], vs[0]));
    print_check("computeGeneralizedGravity", computeGeneralizedGravity(model, data, qs[0]));
    J.setZero();
    computeFrameJacobian(model, data, qs[0], fid, LOCAL_WORLD_ALIGNED, J);
    print_check("computeFrameJacobian", J);
    computeJointJacobiansTimeVariation(model, data, qs[0], vs[0]);
    dJ.setZero();
    getFrameJacobianTimeVariation(model, data, fid, LOCAL_WORLD_ALIGNED, dJ);
    print_check("getFrameJacobianTimeVariation", dJ);
    print_check("rnea", rnea(model, data, qs[0], vs[0], as[0]));
    print_check("computeJointTorqueRegressor",
                computeJointTorqueRegressor(model, data, qs[0], vs[0], as[0]));

    std::vector<double> samples(static_cast<size_t>(repeats));
    const double overhead = clock_overhead();
    for (auto & call : calls) {
      for (int r = -repeats / 10 - 1; r < repeats; ++r) {  // the first passes warm up
        const double t0 = now_ns();
        for (int p = 0; p < PASSES; ++p)
          for (int s = 0; s < nstates; ++s) call.second(s);
        const double t1 = now_ns();
        if (r >= 0) samples[size_t(r)] = (t1 - t0 - overhead) / (nstates * PASSES);
      }
      std::sort(samples.begin(), samples.end());
      std::printf("time %s %.1f %.1f\n", call.first.c_str(), samples[size_t(repeats / 2)],
                  samples[0]);
      std::fflush(stdout);
    }
  } catch (const std::exception & e) {
    std::fprintf(stderr, "pinocchio_native: %s\n", e.what());
    return 1;
  }
  return 0;
}
