// Native timing of Pinocchio on the model the oracle builds (tests/oracle.py), for bench/run.py.
//
//   pinocchio_native MODEL_FILE REPEATS
//
// MODEL_FILE (written by bench/run.py from the Python pin.Model; read by pin_model_file.hpp)
// holds the model, its tip frame and a set of states. Output lines:
//   check NAME v0 v1 ...        results at the first state (run.py compares them with Python)
//   time NAME median_ns min_ns  per call, over REPEATS samples of PASSES passes through all states
// Compiled by run.py and linked with the pin wheel's libpinocchio_default (its explicit
// template instantiations, the release build Python calls).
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
#include "pin_model_file.hpp"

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
    if (!in) throw std::runtime_error(std::string("cannot read ") + argv[1]);
    int nstates;
    FrameIndex fid = 0;
    const Model model = bench_model::read_model(in, fid);
    bench_model::word(in, "states");
    nstates = int(bench_model::number(in));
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
