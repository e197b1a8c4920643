"""What benchmarks/run.py, benchmarks/batch.py and benchmarks/legged.py share: Pinocchio's
model of a robot as C++, the head of the C++ timing program and Pinocchio's routes in it, the
headers' location (the ``bench`` extra's cmeel prefix), the machine's one-line description
that every table and plot names, and how the tables are handed out."""

from __future__ import annotations

import os
import subprocess
import sysconfig
from pathlib import Path

import numpy as np

INPUTS = 64
PIN_DEFINES = ("BOOST_MPL_LIMIT_LIST_SIZE=30", "BOOST_MPL_LIMIT_VECTOR_SIZE=30",
               "BOOST_MPL_CFG_NO_PREPROCESSED_HEADERS", "BOOST_FUSION_INVOKE_MAX_ARITY=12")


def cmeel_prefix() -> Path:
    prefix = Path(sysconfig.get_paths()["purelib"]) / "cmeel.prefix"
    for header in ("pinocchio/fwd.hpp", "eigen3/Eigen/Core", "boost/variant.hpp"):
        if not (prefix / "include" / header).is_file():
            raise SystemExit(f"{prefix / 'include' / header} is missing: python3 -m pip install -e '.[bench]'")
    return prefix


# --- Pinocchio's model as C++ --------------------------------------------------------

_JOINT_TYPES = {"JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRUBX", "JointModelRUBY",
                "JointModelRUBZ", "JointModelPX", "JointModelPY", "JointModelPZ"}


def matrix(values) -> str:
    return ", ".join(repr(float(v)) for v in np.ravel(values))


def se3(placement) -> str:
    R = placement.rotation
    return (f"pinocchio::SE3((Eigen::Matrix3d() << {matrix(R)}).finished(), "
            f"Eigen::Vector3d({matrix(placement.translation)}))")


def joint_lines(robot: str, model) -> list[str]:
    """``addJoint`` and ``appendBodyToJoint`` for every joint of ``model``, in its order."""
    lines = []
    for j in range(1, model.njoints):
        joint = model.joints[j]
        kind = joint.shortname()
        if kind in _JOINT_TYPES or kind == "JointModelFreeFlyer":
            made = f"pinocchio::{kind}()"
        elif kind == "JointModelRevoluteUnaligned":
            made = f"pinocchio::JointModelRevoluteUnaligned(Eigen::Vector3d({matrix(joint.extract().axis)}))"
        else:
            raise SystemExit(f"{robot}: joint kind {kind} not written by the benchmark")
        inertia = model.inertias[j]
        lines.append(f"  {{ auto id = model.addJoint({model.parents[j]}, {made}, {se3(model.jointPlacements[j])}, "
                     f"\"{model.names[j]}\");")
        lines.append(f"    model.appendBodyToJoint(id, pinocchio::Inertia({inertia.mass!r}, "
                     f"Eigen::Vector3d({matrix(inertia.lever)}), "
                     f"(Eigen::Matrix3d() << {matrix(inertia.inertia)}).finished())); }}")
    return lines


def model_source(robot: str, model, frame: str) -> str:
    """C++ that builds ``model`` (a chain) joint by joint, with the tip frame."""
    lines = [f"static void build_{robot}(pinocchio::Model &model, pinocchio::FrameIndex &tip, "
             "pinocchio::JointIndex &tip_joint, pinocchio::SE3 &tip_placement) {"]
    lines += joint_lines(robot, model)
    f = model.frames[model.getFrameId(frame)]
    lines.append(f"  tip_joint = {f.parentJoint}; tip_placement = {se3(f.placement)};")
    lines.append("  tip = model.addFrame(pinocchio::Frame(\"tip\", tip_joint, tip_placement, pinocchio::OP_FRAME));")
    lines.append(f"  model.gravity.linear(Eigen::Vector3d({matrix(model.gravity.linear)}));")
    lines.append("}")
    return "\n".join(lines)


# --- the C++ program -----------------------------------------------------------------

PROGRAM_HEAD = r"""
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/compute-all-terms.hpp>
#include <pinocchio/constraints.hpp>
#include <pinocchio/algorithm/delassus.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/multibody.hpp>
#include <Eigen/Cholesky>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

extern "C" {
%(includes)s
}

using Matrix6 = Eigen::Matrix<double, 6, 6>;
using RigidConstraintModel = pinocchio::RigidConstraintModelTpl<double, 0>;
using RigidConstraintData = pinocchio::RigidConstraintDataTpl<double, 0>;
using Vector6 = Eigen::Matrix<double, 6, 1>;
static volatile double sink;

struct Contender { std::string name; std::function<double(int)> run; std::vector<double> ns; };

static void time_all(const char *robot, std::vector<Contender> &contenders, int inputs) {
  const int rounds = 31, reps = 20;
  for (int r = 0; r < rounds; ++r) {
    for (auto &c : contenders) {
      double acc = 0.0;
      auto t0 = std::chrono::steady_clock::now();
      for (int k = 0; k < reps; ++k)
        for (int i = 0; i < inputs; ++i) acc += c.run(i);
      auto t1 = std::chrono::steady_clock::now();
      sink = sink + acc;
      c.ns.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count() / (reps * inputs));
    }
  }
  for (auto &c : contenders) {
    std::sort(c.ns.begin(), c.ns.end());
    std::printf("{\"robot\": \"%%s\", \"contender\": \"%%s\", \"ns\": %%.2f}\n", robot, c.name.c_str(), c.ns[c.ns.size() / 2]);
  }
}
"""

#: A robot's Pinocchio model, its inputs and Pinocchio's routes to Λ and to Λ, μ, p (the
#: opening of every robot's timing function, here and in benchmarks/batch.py).
PIN_ROUTES = r"""static void bench_%(robot)s() {
  pinocchio::Model model;
  pinocchio::FrameIndex tip;
  pinocchio::JointIndex tip_joint;
  pinocchio::SE3 tip_placement;
  build_%(robot)s(model, tip, tip_joint, tip_placement);
  pinocchio::Data data(model);
  const int n = %(nv)d, inputs = %(inputs)d;
  static const double Q[] = {%(q)s};
  static const double QPIN[] = {%(qpin)s};
  static const double QD[] = {%(qd)s};
  auto qpin = [&](int i) { return Eigen::Map<const Eigen::VectorXd>(QPIN + i * model.nq, model.nq); };
  auto qd = [&](int i) { return Eigen::Map<const Eigen::VectorXd>(QD + i * n, n); };
  Eigen::MatrixXd J(6, n), Minv(n, n);
  double lam[36], mu[6], p[6];

  RigidConstraintModel contact(pinocchio::CONTACT_6D, model, tip_joint, tip_placement, pinocchio::LOCAL);
  std::vector<RigidConstraintModel> contacts{contact};
  std::vector<RigidConstraintData> contact_datas{RigidConstraintData(contact)};
  Eigen::MatrixXd delassus(6, 6);

  auto pin_lambda = [&](int i, Matrix6 &L) {
    pinocchio::computeMinverse(model, data, qpin(i));
    data.Minv.triangularView<Eigen::StrictlyLower>() = data.Minv.transpose().triangularView<Eigen::StrictlyLower>();
    J.setZero();
    pinocchio::computeFrameJacobian(model, data, qpin(i), tip, pinocchio::LOCAL_WORLD_ALIGNED, J);
    Matrix6 omega = J * data.Minv * J.transpose();
    L = omega.llt().solve(Matrix6::Identity());
  };
  auto pin_dynamics = [&](int i, Matrix6 &L, Vector6 &m, Vector6 &g) {
    pin_lambda(i, L);
    Eigen::VectorXd h = pinocchio::nonLinearEffects(model, data, qpin(i), qd(i));
    Eigen::VectorXd grav = pinocchio::computeGeneralizedGravity(model, data, qpin(i));
    pinocchio::forwardKinematics(model, data, qpin(i), qd(i), Eigen::VectorXd::Zero(n));
    pinocchio::Motion a = pinocchio::getFrameClassicalAcceleration(model, data, tip, pinocchio::LOCAL_WORLD_ALIGNED);
    Eigen::MatrixXd JMinv = J * data.Minv;
    m = L * (JMinv * (h - grav) - a.toVector());
    g = L * (JMinv * grav);
  };
  auto pin_delassus = [&](int i, Matrix6 &L) {
    pinocchio::computeDelassusMatrix(model, data, qpin(i), contacts, contact_datas, delassus);
    Matrix6 omega = delassus;
    L = omega.llt().solve(Matrix6::Identity());
  };

"""

def numbers(arrays) -> str:
    """A C initialiser's numbers: every entry of every array, in order, as Python's repr."""
    return ", ".join(repr(float(v)) for a in arrays for v in np.ravel(a))


def machine() -> str:
    cpu = "unknown CPU"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    gcc = subprocess.run(["gcc", "-dumpfullversion"], capture_output=True, text=True).stdout.strip()
    return f"{cpu}, {os.cpu_count()} cores, gcc {gcc}"


def publish(text: str, markdown: Path | None) -> None:
    """The tables printed, and written to ``markdown`` too where one is named (``--markdown``)."""
    print(text)
    if markdown:
        markdown.write_text(text + "\n")
