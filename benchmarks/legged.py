"""``python3 benchmarks/legged.py``: the whole-body law ``NAME_wbc`` against Pinocchio in C++.

    python3 -m pip install -e '.[bench]'
    python3 benchmarks/legged.py                          # Go2 and Talos, -O2 and -O3 -march=native
    python3 benchmarks/legged.py --robots go2 --flags=-O2
    python3 benchmarks/legged.py --markdown legged.md     # also write the tables to legged.md
    python3 benchmarks/legged.py --results build/bench/legged/legged_results.json   # print, time nothing

For each robot of CASES it generates ``--functions wbc``, writes Pinocchio's model of the
same reduced robot as C++ (every joint, the contact and task frames), and builds one C++
program per flag set with the generated C and Pinocchio's headers, C99 and C++17 with the
same flags. Pinocchio computes the same law as a user would write it:

- the rigid-body terms (``pin_terms``, also timed alone): ``crba`` (M, its upper triangle),
  ``nonLinearEffects`` (h), ``computeJointJacobians`` and one ``getFrameJacobian``
  (LOCAL_WORLD_ALIGNED) per frame, its rows picked (3 for a point foot, 6 for a flat foot or
  a pose), ``forwardKinematics(q, q̇, 0)`` and each frame's ``getFrameClassicalAcceleration``
  for J̇q̇;
- then the dense solves, in two variants that differ only in how they solve with M:
  ``pin_llt``, Eigen's ``LLT<MatrixXd, Upper>`` of M = L Lᵀ, Z = L⁻¹ Jᵀ and Ω = Zᵀ Z (a
  symmetric rank update); and ``pin_sparse``, Pinocchio's ``cholesky::decompose`` (M = U D
  Uᵀ in the tree's sparsity), Z = D^-1/2 U⁻¹ Jᵀ by ``cholesky::Uiv`` and Ω = Zᵀ Z, the solve
  with M by ``cholesky::solve``;
- Ω's LLT and the law in the form of docs/design.md, "The control law without forming Λ":
  Γ = Jᵀ Ω⁻¹ (a_des − J M⁻¹ (Sᵀτ₀ − h) − J̇q̇) + Sᵀτ₀, then G = J_c,bᵀ W J_c,b (a fixed-size
  6 × 6 LLT), f = W J_c,b G⁻¹ Γ_b, τ = Γ_a − J_c,aᵀ f.

Every matrix is allocated once, outside the timed calls (no contender calls malloc inside a
call: counted once with a malloc wrapper linked in, at -O2). Before timing, the program compares
both variants' τ and f with the generated function's on every timed state and stops unless
the largest relative difference is below CHECK_LIMIT; this driver then compares the C++
route's outputs with the numpy reference of the test suite (osc_codegen.reference,
``ReferenceValues.whole_body``). The timing runs every contender in turn, round after round
(the order rotated each round), ROUNDS rounds of REPS passes over the INPUTS states, and
reports each contender's median ns per call and the median of its per-round time over the
generated function's; the program runs RUNS times, and the table gives the median over the
runs and the range of the ratio across them.

Timings are not tests: they depend on the machine.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

import common  # benchmarks/common.py, beside this file
import numpy as np

from osc_codegen.catalog import GenerationOptions
from osc_codegen.examples import EXAMPLES, Example
from osc_codegen.model import load_robot
from osc_codegen.output import write_folder
from osc_codegen.reference import Reference
from osc_codegen.render import generate_package

REPO = Path(__file__).resolve().parent.parent

#: The robots: Go2 with four point feet and the trunk's pose (18 rows, nv = 18: no null
#: space, τ₀ does nothing), and Talos with two flat feet, both grippers and the upper torso
#: (30 rows, nv = 34: τ₀ acts in a 4-dimensional null space).
CASES: dict[str, Example] = {
    "go2": EXAMPLES["go2"],
    "talos": Example("talos_data/robots/talos_full_v2.urdf", "gripper_left_base_link", floating_base=True,
                     more_tips=(("gripper_right_base_link", "all"), ("torso_2_link", "all")),
                     contacts=(("left_sole_link", "all"), ("right_sole_link", "all"))),
}
#: Each robot's stances, cycled over the timed states (neither route's time depends on it).
STANCES = {"go2": ((1, 1, 1, 1), (0, 1, 1, 1), (1, 0, 1, 1), (1, 1, 0, 1), (1, 1, 1, 0), (1, 0.5, 1, 0.25)),
           "talos": ((1, 1), (1, 0), (0, 1), (0.3, 1))}
TARGETS = {"go2": 3.0}  # against the faster Pinocchio variant, at -O2
FLAG_SETS = {"-O2": ("-O2",), "-O3 -march=native": ("-O3", "-march=native")}
INPUTS = common.INPUTS
ROUNDS, REPS, RUNS = 101, 5, 5
CHECK_LIMIT = 1e-8
#: States are drawn at random within the joint limits and kept where Ω and the stance's 6 × 6
#: Gram matrix are well conditioned, so a relative difference measures the code, not the pose.
COND_LIMIT = 1e6
CONTENDERS = ("gen", "pin_llt", "pin_sparse", "pin_terms")

PROGRAM_TAIL = r"""
#include <pinocchio/algorithm/cholesky.hpp>
#include <pinocchio/algorithm/crba.hpp>

/* Every contender in turn, the order rotated each round: per contender the median ns per call,
   per Pinocchio contender the median and quartiles of its per-round time over the first's. */
static void time_rounds(const char *robot, std::vector<Contender> &c, int inputs, int rounds, int reps) {
  const size_t n = c.size();
  std::vector<std::vector<double>> ratio(n);
  for (int r = -1; r < rounds; ++r) {  /* round -1 warms the caches and is dropped */
    std::vector<double> t(n);
    for (size_t s = 0; s < n; ++s) {
      const size_t j = (s + (size_t)(r + 1)) % n;
      double acc = 0.0;
      auto t0 = std::chrono::steady_clock::now();
      for (int k = 0; k < reps; ++k)
        for (int i = 0; i < inputs; ++i) acc += c[j].run(i);
      auto t1 = std::chrono::steady_clock::now();
      sink = sink + acc;
      t[j] = std::chrono::duration<double, std::nano>(t1 - t0).count() / (reps * inputs);
    }
    if (r < 0) continue;
    for (size_t j = 0; j < n; ++j) {
      c[j].ns.push_back(t[j]);
      ratio[j].push_back(t[j] / t[0]);
    }
  }
  for (size_t j = 0; j < n; ++j) {
    std::sort(c[j].ns.begin(), c[j].ns.end());
    std::sort(ratio[j].begin(), ratio[j].end());
    const size_t m = ratio[j].size();
    std::printf("{\"robot\": \"%s\", \"contender\": \"%s\", \"ns\": %.2f, \"ratio\": %.4f, "
                "\"ratio_q1\": %.4f, \"ratio_q3\": %.4f}\n", robot, c[j].name.c_str(), c[j].ns[m / 2],
                ratio[j][m / 2], ratio[j][m / 4], ratio[j][(3 * m) / 4]);
  }
}
"""

ROBOT_BLOCK = r"""
static int bench_%(robot)s(bool check_only) {
  pinocchio::Model model;
  std::vector<pinocchio::FrameIndex> frames;
  build_%(robot)s(model, frames);
  pinocchio::Data data(model);
  const int nq = %(nq)d, nv = %(nv)d, na = nv - 6, m = %(m)d, mc = %(mc)d, nc = %(nc)d, inputs = %(inputs)d;
  static const double Q[] = {%(q)s};
  static const double QPIN[] = {%(qpin)s};
  static const double QD[] = {%(qd)s};
  static const double QDPIN[] = {%(qdpin)s};
  static const double STANCE[] = {%(stance)s};
  static const double ADES[] = {%(ades)s};
  static const double TAU0[] = {%(tau0)s};       /* osc-codegen's joint order */
  static const double TAU0PIN[] = {%(tau0pin)s}; /* Pinocchio's */
  static const int START[] = {%(start)s}, FIRST[] = {%(first)s}, COUNT[] = {%(count)s};  /* per frame */
  static const int CONTACT_OF_ROW[] = {%(contact_of_row)s};
  static const int PERM[] = {%(perm)s};  /* Pinocchio's actuated index of osc-codegen's k-th */
  auto qpin = [&](int i) { return Eigen::Map<const Eigen::VectorXd>(QPIN + i * model.nq, model.nq); };
  auto qdpin = [&](int i) { return Eigen::Map<const Eigen::VectorXd>(QDPIN + i * nv, nv); };
  auto ades = [&](int i) { return Eigen::Map<const Eigen::VectorXd>(ADES + i * m, m); };
  auto tau0pin = [&](int i) { return Eigen::Map<const Eigen::VectorXd>(TAU0PIN + i * na, na); };

  Eigen::MatrixXd J(m, nv), J6(6, nv), Z(nv, m), Omega(m, m), JcbW(mc, 6);
  Eigen::VectorXd bias(m), b(nv), r(m), gamma(nv), w(mc), f(mc), tau(na);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(nv);
  Eigen::LLT<Eigen::MatrixXd, Eigen::Upper> llt_M(nv);
  Eigen::LLT<Eigen::MatrixXd> llt_Omega(m);
  Eigen::LLT<Matrix6> llt_G;
  Matrix6 G;
  Vector6 y;
  std::vector<double> tau_gen(na), f_gen(mc);

  /* M (upper triangle), h, the stacked J and J'q' */
  auto terms = [&](int i) {
    pinocchio::crba(model, data, qpin(i));
    pinocchio::nonLinearEffects(model, data, qpin(i), qdpin(i));
    pinocchio::computeJointJacobians(model, data, qpin(i));
    for (size_t t = 0; t < frames.size(); ++t) {
      J6.setZero();
      pinocchio::getFrameJacobian(model, data, frames[t], pinocchio::LOCAL_WORLD_ALIGNED, J6);
      J.middleRows(START[t], COUNT[t]) = J6.middleRows(FIRST[t], COUNT[t]);
    }
    pinocchio::forwardKinematics(model, data, qpin(i), qdpin(i), zero);
    for (size_t t = 0; t < frames.size(); ++t)
      bias.segment(START[t], COUNT[t]) = pinocchio::getFrameClassicalAcceleration(
          model, data, frames[t], pinocchio::LOCAL_WORLD_ALIGNED).toVector().segment(FIRST[t], COUNT[t]);
  };
  /* r = a_des - J M^-1 (S^T tau0 - h) - J'q' (b holds M^-1 (S^T tau0 - h)), then Gamma, f, tau */
  auto law = [&](int i) {
    r = ades(i) - bias;
    r.noalias() -= J * b;
    llt_Omega.solveInPlace(r);
    gamma.noalias() = J.transpose() * r;
    gamma.tail(na) += tau0pin(i);
    for (int k = 0; k < mc; ++k) w(k) = STANCE[i * nc + CONTACT_OF_ROW[k]];
    const auto Jcb = J.topLeftCorner(mc, 6);
    JcbW = w.asDiagonal() * Jcb;  /* in a buffer: the triple product would allocate a temporary */
    G.noalias() = Jcb.transpose() * JcbW;
    llt_G.compute(G);
    y = llt_G.solve(gamma.head<6>());
    f.noalias() = Jcb * y;
    f.array() *= w.array();
    tau = gamma.tail(na);
    tau.noalias() -= J.block(0, 6, mc, na).transpose() * f;
  };
  /* Omega = Z^T Z with Z = L^-1 J^T (M = L L^T): one triangular solve, a symmetric product, each
     half the work of M^-1 J^T and J (M^-1 J^T); the LLT of Omega reads the lower triangle. */
  auto pin_llt = [&](int i) {
    terms(i);
    llt_M.compute(data.M);
    Z = J.transpose();
    llt_M.matrixL().solveInPlace(Z);
    Omega.setZero();
    Omega.selfadjointView<Eigen::Lower>().rankUpdate(Z.transpose());
    llt_Omega.compute(Omega);
    b = -data.nle;
    b.tail(na) += tau0pin(i);
    llt_M.solveInPlace(b);
    law(i);
  };
  /* The same with M = U D U^T in the tree's sparsity: Z = D^-1/2 U^-1 J^T. */
  auto pin_sparse = [&](int i) {
    terms(i);
    pinocchio::cholesky::decompose(model, data);
    Z = J.transpose();
    pinocchio::cholesky::Uiv(model, data, Z);
    for (int k = 0; k < nv; ++k) Z.row(k) *= std::sqrt(data.Dinv(k));
    Omega.setZero();
    Omega.selfadjointView<Eigen::Lower>().rankUpdate(Z.transpose());
    llt_Omega.compute(Omega);
    b = -data.nle;
    b.tail(na) += tau0pin(i);
    pinocchio::cholesky::solve(model, data, b);
    law(i);
  };
  auto gen = [&](int i) {
    return %(name)s_wbc(Q + i * nq, QD + i * nv, STANCE + i * nc, ADES + i * m, TAU0 + i * na,
                        tau_gen.data(), f_gen.data());
  };

  /* Both Pinocchio variants agree with the generated function before anything is timed. */
  {
    double worst_tau = 0.0, worst_f = 0.0;
    int codes = 0;
    std::printf("{\"robot\": \"%(robot)s\", \"outputs\": [");
    for (int i = 0; i < inputs; ++i) {
      codes += gen(i) != 0;
      for (int variant = 0; variant < 2; ++variant) {
        if (variant == 0) pin_llt(i); else pin_sparse(i);
        double dt = 0.0, nt = 0.0, df = 0.0, nf = 0.0;
        for (int k = 0; k < na; ++k) {
          dt += (tau_gen[k] - tau(PERM[k])) * (tau_gen[k] - tau(PERM[k]));
          nt += tau(PERM[k]) * tau(PERM[k]);
        }
        for (int k = 0; k < mc; ++k) {
          df += (f_gen[k] - f(k)) * (f_gen[k] - f(k));
          nf += f(k) * f(k);
        }
        worst_tau = std::max(worst_tau, std::sqrt(dt / nt));
        worst_f = std::max(worst_f, std::sqrt(df / nf));
      }
      std::printf("%%s[", i ? ", " : "");  /* the sparse variant's tau (osc-codegen's order) and f */
      for (int k = 0; k < na; ++k) std::printf("%%s%%.17g", k ? ", " : "", tau(PERM[k]));
      for (int k = 0; k < mc; ++k) std::printf(", %%.17g", f(k));
      std::printf("]");
    }
    std::printf("]}\n");
    std::printf("{\"robot\": \"%(robot)s\", \"check\": {\"tau\": %%.3e, \"force\": %%.3e, \"codes\": %%d}}\n",
                worst_tau, worst_f, codes);
    if (codes || !(worst_tau < %(limit)g) || !(worst_f < %(limit)g)) {
      std::fprintf(stderr, "%(robot)s: the C++ route and the generated wbc disagree\n");
      return 1;
    }
  }
  if (check_only) return 0;

  std::vector<Contender> contenders = {
    {"gen", [&](int i) { gen(i); return tau_gen[0] + f_gen[0]; }, {}},
    {"pin_llt", [&](int i) { pin_llt(i); return tau(0) + f(0); }, {}},
    {"pin_sparse", [&](int i) { pin_sparse(i); return tau(0) + f(0); }, {}},
    {"pin_terms", [&](int i) { terms(i); return J(0, 0) + bias(0) + data.M(0, 0) + data.nle(0); }, {}},
  };
  time_rounds("%(robot)s", contenders, inputs, %(rounds)d, %(reps)d);
  return 0;
}
"""


def frames_model_source(robot: str, model, frames: tuple[str, ...]) -> str:
    """C++ that builds ``model`` (a tree under a free-flyer) joint by joint, with one operational
    frame per task or contact frame, in the stacked order."""
    if np.any(np.asarray(model.armature) != 0.0):
        raise SystemExit(f"{robot}: armature is not written by the benchmark")
    lines = [f"static void build_{robot}(pinocchio::Model &model, std::vector<pinocchio::FrameIndex> &frames) {{"]
    lines += common.joint_lines(robot, model)
    for t, name in enumerate(frames):
        f = model.frames[model.getFrameId(name)]
        lines.append(f"  frames.push_back(model.addFrame(pinocchio::Frame(\"frame{t}\", {f.parentJoint}, "
                     f"{common.se3(f.placement)}, pinocchio::OP_FRAME)));")
    lines.append(f"  model.gravity.linear(Eigen::Vector3d({common.matrix(model.gravity.linear)}));")
    lines.append("}")
    return "\n".join(lines)


def _states(robot: str, reference: Reference, options: GenerationOptions, nv: int) -> dict:
    """INPUTS random states with their stance, a_des (0 on a stance contact's rows) and τ₀,
    where Ω and the stance's Gram matrix are well conditioned; and the numpy reference's
    outputs at each."""
    rng = np.random.default_rng(7)
    na, stances = nv - 6, STANCES[robot]
    states = {key: [] for key in ("q", "qd", "stance", "a_des", "tau0", "expected")}
    tries = 0
    while len(states["q"]) < INPUTS:
        tries += 1
        if tries > 50 * INPUTS:
            raise SystemExit(f"{robot}: too few well-conditioned random states")
        stance = np.array(stances[len(states["q"]) % len(stances)], dtype=float)
        q = reference.random_configuration(rng)
        qd = rng.uniform(-1.0, 1.0, nv)
        values = reference.values(q, qd)
        if np.linalg.cond(values.omega) > COND_LIMIT or np.linalg.cond(values.stance_gram(stance)) > COND_LIMIT:
            continue
        a_des = rng.normal(size=options.task_dim)
        for k, (start, end) in enumerate(options.contact_rows):
            if stance[k] > 0:
                a_des[start:end] = 0.0  # a stance foot held
        tau0 = 5.0 * rng.normal(size=na)
        tau, force = values.whole_body(stance, a_des, tau0)
        for key, value in zip(states, (q, qd, stance, a_des, tau0, np.concatenate([tau, force]))):
            states[key].append(value)
    return states


def prepare(build: Path, robots: list[str]) -> tuple[str, dict]:
    """Generate every robot's ``wbc`` into build/src; the C++ program and what the tables need."""
    info, models, blocks, includes = {}, [], [], []
    for robot in robots:
        example = CASES[robot]
        loaded = load_robot(example.spec())
        options = example.options(functions=("wbc",))
        start = time.perf_counter()
        package = generate_package(loaded, options, robot)
        seconds = time.perf_counter() - start
        print(f"[{robot}] generated wbc in {seconds:.0f} s", file=sys.stderr)
        folder = build / "src" / robot
        old = {f.name: f.read_text(encoding="utf-8") for f in folder.iterdir()} if folder.is_dir() else {}
        if old != package.files:  # an unchanged folder keeps its times, so its objects are reused
            write_folder(folder, package.files)
        includes.append(f'#include "{robot}.h"')
        reference = Reference.of(loaded, options)
        nv, nq = loaded.chain.nv, reference.nq
        states = _states(robot, reference, options, nv)
        frames = loaded.reference_frames
        rows = options.rows_per_tip
        if any(r != list(range(r[0], r[0] + len(r))) for r in rows):
            raise SystemExit(f"{robot}: the benchmark picks contiguous rows of each frame only")
        starts = np.cumsum([0] + [len(r) for r in rows])[:-1]
        contact_of_row = [k for k, (start, end) in enumerate(options.contact_rows) for _ in range(start, end)]
        perm = [int(reference.perm[6 + k]) - 6 for k in range(nv - 6)]
        block = ROBOT_BLOCK % {
            "robot": robot, "name": robot, "nq": nq, "nv": nv, "m": options.task_dim, "mc": options.contact_dim,
            "nc": options.contacts, "inputs": INPUTS, "rounds": ROUNDS, "reps": REPS, "limit": CHECK_LIMIT,
            "q": common.numbers(states["q"]), "qpin": common.numbers(reference.pinocchio_q(x) for x in states["q"]),
            "qd": common.numbers(states["qd"]),
            "qdpin": common.numbers(reference.pinocchio_v(x) for x in states["qd"]),
            "stance": common.numbers(states["stance"]), "ades": common.numbers(states["a_des"]),
            "tau0": common.numbers(states["tau0"]),
            "tau0pin": common.numbers(reference.pinocchio_v(np.concatenate([np.zeros(6), x]))[6:]
                                      for x in states["tau0"]),
            "start": ", ".join(str(int(s)) for s in starts), "first": ", ".join(str(r[0]) for r in rows),
            "count": ", ".join(str(len(r)) for r in rows), "contact_of_row": ", ".join(map(str, contact_of_row)),
            "perm": ", ".join(map(str, perm)),
        }
        models.append(frames_model_source(robot, loaded.reference, frames))
        blocks.append(block)
        entry = package.manifest["functions"]["wbc"]
        info[robot] = {"ops": entry["ops"], "nv": nv, "nq": nq, "rows": options.task_dim,
                       "contact_rows": options.contact_dim, "frames": list(frames),
                       "tasks": [",".join(t) for t in options.tasks], "generation_seconds": seconds,
                       "c_bytes": len(package.files[f"{robot}.c"].encode()),
                       "expected": [list(map(float, e)) for e in states["expected"]]}
    main = ("int main(int argc, char **argv) {\n  const bool check_only = argc > 1;\n  int failed = 0;\n"
            + "".join(f"  failed |= bench_{r}(check_only);\n" for r in robots) + "  return failed;\n}\n")
    program = (common.PROGRAM_HEAD % {"includes": "\n".join(includes)} + PROGRAM_TAIL + "\n".join(models)
               + "\n".join(blocks) + main)
    return program, info


def build_program(build: Path, robots: list[str], program: str, label: str,
                  flags: tuple[str, ...]) -> tuple[Path, dict]:
    """Compile the generated C (an object is reused while newer than its source) and the C++
    program (reused while its source and the objects are unchanged); the binary and the compile
    times of what was compiled."""
    prefix = common.cmeel_prefix()
    out = build / label.replace(" ", "").replace("-", "_")
    out.mkdir(parents=True, exist_ok=True)
    source = out / "bench.cpp"
    if not source.is_file() or source.read_text() != program:
        source.write_text(program)
    seconds, objects, includes = {}, [], []
    for robot in robots:
        folder = build / "src" / robot
        c, obj = folder / f"{robot}.c", out / f"{robot}.o"
        includes.append(f"-I{folder}")
        objects.append(obj)
        if obj.is_file() and obj.stat().st_mtime > c.stat().st_mtime:
            continue
        print(f"[{label}] gcc {' '.join(flags)} on {c.name} ({c.stat().st_size / 1e6:.1f} MB) ...", file=sys.stderr)
        start = time.perf_counter()
        subprocess.run(["gcc", "-std=c99", *flags, "-c", str(c), "-I", str(folder), "-o", str(obj)], check=True)
        seconds[f"gcc {c.name}"] = time.perf_counter() - start
    binary = out / "bench"
    newest = max([source.stat().st_mtime] + [o.stat().st_mtime for o in objects])
    if not binary.is_file() or binary.stat().st_mtime < newest:
        print(f"[{label}] compiling the C++ program with Pinocchio's headers (a few minutes) ...", file=sys.stderr)
        start = time.perf_counter()
        subprocess.run(["g++", "-std=c++17", *flags, "-DNDEBUG", "-Wno-deprecated-declarations",
                        *[f"-D{d}" for d in common.PIN_DEFINES], f"-I{prefix / 'include'}",
                        f"-I{prefix / 'include' / 'eigen3'}", *includes, str(source), *map(str, objects),
                        "-o", str(binary), "-lm"], check=True)
        seconds["g++ bench.cpp"] = time.perf_counter() - start
    return binary, seconds


def run_program(binary: Path, info: dict, runs: int) -> dict:
    """The check once, then ``runs`` timed runs; the C++ route's outputs are compared with the
    numpy reference's here."""
    check = subprocess.run([str(binary), "--check"], capture_output=True, text=True)
    lines = [json.loads(line) for line in check.stdout.splitlines() if line.startswith("{")]
    if check.returncode:
        raise SystemExit(f"{binary}: {check.stderr.strip()} ({[x for x in lines if 'check' in x]})")
    saved = {"check": {}, "runs": []}
    for line in lines:
        robot = line["robot"]
        if "outputs" in line:
            ours, theirs = np.array(line["outputs"]), np.array(info[robot]["expected"])
            na = info[robot]["nv"] - 6
            saved.setdefault("numpy", {})[robot] = {
                "tau": max(np.linalg.norm(a[:na] - b[:na]) / np.linalg.norm(b[:na]) for a, b in zip(ours, theirs)),
                "force": max(np.linalg.norm(a[na:] - b[na:]) / np.linalg.norm(b[na:]) for a, b in zip(ours, theirs))}
        elif "check" in line:
            saved["check"][robot] = line["check"]
    worst = max(v for c in saved["numpy"].values() for v in c.values())
    if not worst < CHECK_LIMIT:
        raise SystemExit(f"the C++ route is {worst:.1e} off the numpy reference: {saved['numpy']}")
    for run in range(runs):
        print(f"  timing, run {run + 1} of {runs} ...", file=sys.stderr)
        timed = subprocess.run([str(binary)], check=True, capture_output=True, text=True)
        saved["runs"].append([json.loads(line) for line in timed.stdout.splitlines()
                              if line.startswith("{") and "contender" in line])
    return saved


def _summary(saved: dict, robot: str) -> dict[str, dict]:
    """Per contender, over the runs: the median of the runs' median ns and ratios, and the
    smallest and largest run's ratio."""
    out = {}
    for contender in CONTENDERS:
        rows = [r for run in saved["runs"] for r in run if r["robot"] == robot and r["contender"] == contender]
        ratios = [r["ratio"] for r in rows]  # its time over the generated function's, per round
        out[contender] = {"ns": float(np.median([r["ns"] for r in rows])), "speedup": float(np.median(ratios)),
                          "low": min(ratios), "high": max(ratios)}
    return out


def tables(saved: dict) -> str:
    info = saved["info"]
    lines = []
    for label, results in saved["results"].items():
        lines += [f"#### Flags `{label}` ({saved['machine']})", "",
                  "| robot | nv | rows (contact + task) | `wbc` ops | generated ns | Pinocchio, Eigen LLT of M, ns "
                  "| speed-up | Pinocchio, `cholesky::decompose`, ns | speed-up | Pinocchio's terms alone, ns | target |",
                  "|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---|"]
        for robot in info:
            if not any(r["robot"] == robot for run in results["runs"] for r in run):
                continue
            s, i = _summary(results, robot), info[robot]
            cells = []
            for contender in ("pin_llt", "pin_sparse"):
                c = s[contender]
                cells += [f"{c['ns']:.0f}", f"**{c['speedup']:.2f}×** ({c['low']:.2f}–{c['high']:.2f})"]
            target = TARGETS.get(robot)
            best = min(s["pin_llt"]["speedup"], s["pin_sparse"]["speedup"])
            met = "-" if target is None else f"≥ {target:g}×: {'met' if best >= target else '**not met**'}"
            lines.append(f"| {robot} | {i['nv']} | {i['rows']} ({i['contact_rows']} + {i['rows'] - i['contact_rows']}) "
                         f"| {i['ops']} | {s['gen']['ns']:.0f} | " + " | ".join(cells) + f" | {s['pin_terms']['ns']:.0f} | {met} |")
        lines.append("")
        lines.append("Largest relative difference (2-norm, over the timed states) of the C++ route's τ and f to the "
                     "generated `wbc`'s: " + "; ".join(
                         f"{robot} τ {c['tau']:.1e}, f {c['force']:.1e}" for robot, c in results["check"].items())
                     + "; to the numpy reference's: " + "; ".join(
                         f"{robot} τ {c['tau']:.1e}, f {c['force']:.1e}" for robot, c in results["numpy"].items())
                     + ".")
        if results.get("seconds"):
            lines.append("Compile times (wall clock): " + ", ".join(
                f"{k} {v:.0f} s" for k, v in results["seconds"].items()) + ".")
        lines.append("")
    return "\n".join(lines)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--build", type=Path, default=REPO / "build" / "bench" / "legged",
                   help="scratch folder (default build/bench/legged)")
    p.add_argument("--robots", default=",".join(CASES), help=f"comma-separated, of {', '.join(CASES)}")
    p.add_argument("--flags", choices=sorted(FLAG_SETS), action="append", help="only these flag sets")
    p.add_argument("--runs", type=int, default=RUNS, help=f"timed runs of each program (default {RUNS})")
    p.add_argument("--markdown", type=Path, help="also write the tables to this file")
    p.add_argument("--results", type=Path, help="print the tables of an earlier run's JSON, time nothing")
    args = p.parse_args()
    if args.results:
        saved = json.loads(args.results.read_text())
    else:
        robots = args.robots.split(",")
        unknown = [r for r in robots if r not in CASES]
        if unknown:
            raise SystemExit(f"--robots: unknown {', '.join(unknown)}")
        args.build.mkdir(parents=True, exist_ok=True)
        program, info = prepare(args.build, robots)
        saved = {"machine": common.machine(), "info": info, "results": {}}
        for label in args.flags or FLAG_SETS:
            binary, seconds = build_program(args.build, robots, program, label, FLAG_SETS[label])
            print(f"[{label}] checking and timing ...", file=sys.stderr)
            saved["results"][label] = {**run_program(binary, info, args.runs), "seconds": seconds}
        (args.build / "legged_results.json").write_text(json.dumps(saved, indent=1))
    common.publish(tables(saved), args.markdown)
    return 0


if __name__ == "__main__":
    sys.exit(main())
