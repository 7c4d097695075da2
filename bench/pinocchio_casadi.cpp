// The strongest peer of generated code: Pinocchio's own algorithms run once on casadi::SX
// ("Pinocchio-CasADi"), for bench/peer.py.
//
//   pinocchio_casadi MODEL_FILE OUT_DIR
//
// MODEL_FILE is the file bench/run.py writes for both Pinocchio harnesses (read by
// pin_model_file.hpp; its states are not used here). The model is cast to Scalar = casadi::SX and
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
#include "pin_model_file.hpp"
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
    std::ifstream in(argv[1]);
    if (!in) throw std::runtime_error(std::string("cannot read ") + argv[1]);
    const pinocchio::Model model = bench_model::read_model(in, tip);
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
