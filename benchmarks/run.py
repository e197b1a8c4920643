"""The benchmark: generated code (both routes) against Pinocchio in C++, in one process.

    python3 -m pip install -e '.[bench]'
    python3 benchmarks/run.py                 # Panda, UR5, Kinova at -O2 and -O3 -march=native
    python3 benchmarks/run.py --scaling       # operation counts of random chains, n = 6 ... 96
    python3 benchmarks/run.py --markdown BENCHMARKS.md   # also write the tables and the plot

For each robot it generates the recursive package (the product) and the naive one
(``--algorithm naive``: M by CRBA, its Cholesky factor, J M⁻¹ Jᵀ), writes Pinocchio's
model of the same reduced robot as C++ (no URDF parser needed), and builds one C++
program with the generated C and Pinocchio's headers (from the ``pin`` wheel; Eigen
from ``cmeel-eigen``) with the same compiler flags. The program times every contender
alternately, round after round, on the same 64 random inputs, and prints the median
ns per call. Pinocchio's contenders are the ones a user would write:

- ``pin_lambda``: ``computeMinverse``, ``computeFrameJacobian`` (LOCAL_WORLD_ALIGNED),
  ``Ω = J M⁻¹ Jᵀ``, an LLT of Ω for Λ;
- ``pin_dynamics``: the same plus ``nonLinearEffects``, ``computeGeneralizedGravity``,
  ``forwardKinematics(q, v, 0)`` and the frame's classical acceleration, for μ and p;
- ``pin_delassus``: Pinocchio's own O(n) route to Ω, ``computeDelassusMatrix`` with a
  6-D constraint on the tip frame (LOCAL), then the LLT for Λ.

Timings are not tests: they depend on the machine. The test suite checks operation
counts, which do not drift.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import sysconfig
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from osc_codegen.examples import EXAMPLES  # noqa: E402
from osc_codegen.catalog import GenerationOptions  # noqa: E402
from osc_codegen.functions import build_functions  # noqa: E402
from osc_codegen.model import ROUND_OFF, load_robot  # noqa: E402
from osc_codegen.output import write_folder  # noqa: E402
from osc_codegen.reference import Reference  # noqa: E402
from osc_codegen.render import generate_package, render_package  # noqa: E402

ROBOTS = ("panda", "ur5", "kinova")
#: The table's rows: the robots as the generator reads them by default (constants exact to
#: round-off), then Panda with every constant as Pinocchio computes it (``--snap-angles 0``)
#: and UR5 and Kinova with ``--snap-angles`` (the documented option for a truncated π, off
#: by default). Pinocchio always keeps the model as it parsed it.
SNAP = 1e-9
ROWS = {**{robot: (robot, ROUND_OFF) for robot in ROBOTS}, "panda_as_parsed": ("panda", 0.0),
        "ur5_snapped": ("ur5", SNAP), "kinova_snapped": ("kinova", SNAP)}
FLAG_SETS = {"-O2": ("-O2",), "-O3 -march=native": ("-O3", "-march=native")}
INPUTS = 64
PIN_DEFINES = ("BOOST_MPL_LIMIT_LIST_SIZE=30", "BOOST_MPL_LIMIT_VECTOR_SIZE=30",
               "BOOST_MPL_CFG_NO_PREPROCESSED_HEADERS", "BOOST_FUSION_INVOKE_MAX_ARITY=12")
KEYS = ("lambda", "dynamics")


def cmeel_prefix() -> Path:
    prefix = Path(sysconfig.get_paths()["purelib"]) / "cmeel.prefix"
    for header in ("pinocchio/fwd.hpp", "eigen3/Eigen/Core", "boost/variant.hpp"):
        if not (prefix / "include" / header).is_file():
            raise SystemExit(f"{prefix / 'include' / header} is missing: python3 -m pip install -e '.[bench]'")
    return prefix


# --- Pinocchio's model as C++ --------------------------------------------------------

_JOINT_TYPES = {"JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRUBX", "JointModelRUBY",
                "JointModelRUBZ", "JointModelPX", "JointModelPY", "JointModelPZ"}


def _matrix(values) -> str:
    return ", ".join(repr(float(v)) for v in np.ravel(values))


def _se3(placement) -> str:
    R = placement.rotation
    return (f"pinocchio::SE3((Eigen::Matrix3d() << {_matrix(R)}).finished(), "
            f"Eigen::Vector3d({_matrix(placement.translation)}))")


def model_source(robot: str, model, frame: str) -> str:
    """C++ that builds ``model`` (a chain) joint by joint, with the tip frame."""
    lines = [f"static void build_{robot}(pinocchio::Model &model, pinocchio::FrameIndex &tip, "
             "pinocchio::JointIndex &tip_joint, pinocchio::SE3 &tip_placement) {"]
    for j in range(1, model.njoints):
        joint = model.joints[j]
        kind = joint.shortname()
        if kind in _JOINT_TYPES:
            made = f"pinocchio::{kind}()"
        elif kind == "JointModelRevoluteUnaligned":
            made = f"pinocchio::JointModelRevoluteUnaligned(Eigen::Vector3d({_matrix(joint.extract().axis)}))"
        else:
            raise SystemExit(f"{robot}: joint kind {kind} not written by the benchmark")
        inertia = model.inertias[j]
        lines.append(f"  {{ auto id = model.addJoint({model.parents[j]}, {made}, {_se3(model.jointPlacements[j])}, "
                     f"\"{model.names[j]}\");")
        lines.append(f"    model.appendBodyToJoint(id, pinocchio::Inertia({inertia.mass!r}, "
                     f"Eigen::Vector3d({_matrix(inertia.lever)}), "
                     f"(Eigen::Matrix3d() << {_matrix(inertia.inertia)}).finished())); }}")
    f = model.frames[model.getFrameId(frame)]
    lines.append(f"  tip_joint = {f.parentJoint}; tip_placement = {_se3(f.placement)};")
    lines.append("  tip = model.addFrame(pinocchio::Frame(\"tip\", tip_joint, tip_placement, pinocchio::OP_FRAME));")
    lines.append(f"  model.gravity.linear(Eigen::Vector3d({_matrix(model.gravity.linear)}));")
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

ROBOT_BLOCK = r"""
static void bench_%(robot)s() {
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

  /* The generated numbers agree with Pinocchio's before anything is timed. */
  {
    Matrix6 L; Vector6 m, g;
    double worst = 0.0;
    for (int i = 0; i < inputs; ++i) {
      pin_dynamics(i, L, m, g);
      %(robot)s_rec_dynamics(Q + i * n, QD + i * n, lam, mu, p);
      Eigen::Map<Matrix6> ours(lam);
      worst = std::max(worst, (ours - L).norm() / L.norm());
      %(robot)s_naive_dynamics(Q + i * n, QD + i * n, lam, mu, p);
      worst = std::max(worst, (ours - L).norm() / L.norm());
      worst = std::max(worst, (Eigen::Map<Vector6>(mu) - m).norm() / std::max(1e-12, m.norm()));
    }
    std::printf("{\"robot\": \"%(robot)s\", \"check\": %%.3e}\n", worst);
  }

  std::vector<Contender> contenders = {
    {"rec_lambda", [&](int i) { %(robot)s_rec_lambda(Q + i * n, lam); return lam[0]; }, {}},
    {"naive_lambda", [&](int i) { %(robot)s_naive_lambda(Q + i * n, lam); return lam[0]; }, {}},
    {"pin_lambda", [&](int i) { Matrix6 L; pin_lambda(i, L); return L(0, 0); }, {}},
    {"pin_delassus", [&](int i) { Matrix6 L; pin_delassus(i, L); return L(0, 0); }, {}},
    {"rec_dynamics", [&](int i) { %(robot)s_rec_dynamics(Q + i * n, QD + i * n, lam, mu, p); return lam[0] + mu[0] + p[0]; }, {}},
    {"naive_dynamics", [&](int i) { %(robot)s_naive_dynamics(Q + i * n, QD + i * n, lam, mu, p); return lam[0] + mu[0] + p[0]; }, {}},
    {"pin_dynamics", [&](int i) { Matrix6 L; Vector6 m, g; pin_dynamics(i, L, m, g); return L(0, 0) + m(0) + g(0); }, {}},
  };
  time_all("%(robot)s", contenders, inputs);
}
"""


def _numbers(arrays) -> str:
    return ", ".join(repr(float(v)) for a in arrays for v in np.ravel(a))


def prepare(build: Path) -> tuple[str, dict]:
    """Generate both routes for every robot; return the C++ program and the operation counts."""
    src = build / "src"
    if src.exists():
        shutil.rmtree(src)
    ops, blocks, models, includes = {}, [], [], []
    for robot, (example, snap) in ROWS.items():
        loaded = load_robot(replace(EXAMPLES[example].spec(), snap_tolerance=snap))
        for algorithm, suffix in (("recursive", "rec"), ("naive", "naive")):
            options = GenerationOptions(frame="world", algorithm=algorithm)
            name = f"{robot}_{suffix}"
            package = generate_package(loaded, options, name)
            write_folder(src / name, package.files)
            includes.append(f'#include "{name}.h"')
            ops[name] = {k: e["ops"] for k, e in package.manifest["functions"].items()}
        reference = Reference.of(loaded, GenerationOptions())
        rng = np.random.default_rng(7)
        q = [reference.random_configuration(rng) for _ in range(INPUTS)]
        qd = [rng.uniform(-2, 2, loaded.chain.n) for _ in range(INPUTS)]
        models.append(model_source(robot, loaded.reference, loaded.reference_frame))
        blocks.append(ROBOT_BLOCK % {"robot": robot, "nv": loaded.chain.n, "inputs": INPUTS, "q": _numbers(q),
                                     "qpin": _numbers(reference.pinocchio_q(x) for x in q), "qd": _numbers(qd)})
    main = "int main() {\n" + "".join(f"  bench_{r}();\n" for r in ROWS) + "  return 0;\n}\n"
    program = PROGRAM_HEAD % {"includes": "\n".join(includes)} + "\n".join(models) + "\n".join(blocks) + main
    return program, ops


def build_and_run(build: Path, program: str, label: str, flags: tuple[str, ...]) -> list[dict]:
    prefix = cmeel_prefix()
    out = build / label.replace(" ", "").replace("-", "_")
    out.mkdir(parents=True, exist_ok=True)
    (out / "bench.cpp").write_text(program)
    objects = []
    for folder in sorted((build / "src").iterdir()):
        obj = out / f"{folder.name}.o"
        subprocess.run(["gcc", "-std=c99", *flags, "-c", str(folder / f"{folder.name}.c"), "-I", str(folder),
                        "-o", str(obj)], check=True)
        objects.append(str(obj))
    includes = [f"-I{build / 'src' / f.name}" for f in sorted((build / "src").iterdir())]
    start = time.perf_counter()
    print(f"[{label}] compiling the C++ program with Pinocchio's headers (a few minutes) ...", file=sys.stderr)
    subprocess.run(["g++", "-std=c++17", *flags, "-DNDEBUG", "-Wno-deprecated-declarations", *[f"-D{d}" for d in PIN_DEFINES],
                    f"-I{prefix / 'include'}", f"-I{prefix / 'include' / 'eigen3'}", *includes,
                    str(out / "bench.cpp"), *objects, "-o", str(out / "bench"), "-lm"], check=True)
    print(f"[{label}] built in {time.perf_counter() - start:.0f} s; timing ...", file=sys.stderr)
    run = subprocess.run([str(out / "bench")], check=True, capture_output=True, text=True)
    return [json.loads(line) for line in run.stdout.splitlines() if line.startswith("{")]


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


def row_label(row: str) -> str:
    example, snap = ROWS[row]
    return example if snap == ROUND_OFF else f"{example}, `--snap-angles {snap:g}`"


def timing_tables(results: dict[str, list[dict]], ops: dict) -> str:
    lines = []
    for label, rows in results.items():
        checks = {r["robot"]: r["check"] for r in rows if "check" in r}
        ns = {(r["robot"], r["contender"]): r["ns"] for r in rows if "ns" in r}
        lines.append(f"### `{label}`\n")
        lines.append("| robot | function | osc-codegen ns | naive ns | Pinocchio ns | Pinocchio Delassus ns "
                     "| vs Pinocchio | vs naive | ops (naive) |")
        lines.append("|---|---|---:|---:|---:|---:|---:|---:|---:|")
        for robot in ROWS:
            if (robot, "rec_lambda") not in ns:
                continue  # a results.json from before the row existed
            for key in KEYS:
                rec, naive, pin = ns[(robot, f"rec_{key}")], ns[(robot, f"naive_{key}")], ns[(robot, f"pin_{key}")]
                delassus = f"{ns[(robot, 'pin_delassus')]:.0f}" if key == "lambda" else "-"
                lines.append(f"| {row_label(robot)} | `{key}` | {rec:.0f} | {naive:.0f} | {pin:.0f} | {delassus} | "
                             f"{pin / rec:.1f}x | {naive / rec:.2f}x | "
                             f"{ops[f'{robot}_rec'][key]} ({ops[f'{robot}_naive'][key]}) |")
        lines.append("")
        lines.append("Largest relative difference of the generated Λ, μ to Pinocchio's on the timed inputs: "
                     + ", ".join(f"{row_label(r)} {c:.1e}" for r, c in checks.items() if r in ROWS) + ".\n")
    return "\n".join(lines)


# --- scaling: operation counts of random chains ----------------------------------------

SCALING = (6, 12, 24, 48, 96)
NAIVE_UP_TO = 48
#: gcc's time on the whole generated file grows faster than linearly (BENCHMARKS.md): measured up to here.
COMPILE_UP_TO = 12


def _compile_seconds(folder: Path, package, name: str) -> float:
    """gcc ``-O2 -c`` on the package's C file, wall-clock seconds."""
    write_folder(folder, package.files)
    start = time.perf_counter()
    subprocess.run(["gcc", "-std=c99", "-O2", "-c", str(folder / f"{name}.c"), "-o", str(folder / "x.o")], check=True)
    return time.perf_counter() - start


def scaling(sizes=SCALING) -> list[dict]:
    sys.path.insert(0, str(REPO / "tests"))
    from urdfs import random_chain  # the test suite's random chains

    from osc_codegen.model import RobotSpec
    import tempfile

    rows = []
    with tempfile.TemporaryDirectory() as scratch:
        for n in sizes:
            urdf = Path(scratch) / f"chain{n}.urdf"
            urdf.write_text(random_chain(n, seed=n))
            loaded = load_robot(RobotSpec(urdf, "tip"))
            row = {"n": n, "naive": None}
            for algorithm in ("recursive", "naive"):
                if algorithm == "naive" and n > NAIVE_UP_TO:
                    continue  # cubic: minutes to trace, and nothing to learn beyond the trend
                # The naive route in the URDF's frames only: it is the baseline, not the product.
                options = GenerationOptions(frame="world", algorithm=algorithm,
                                            frames="auto" if algorithm == "recursive" else "urdf")
                start = time.perf_counter()
                built = build_functions(loaded.chain, options, f"chain{n}")
                package = render_package(loaded, built, options, f"chain{n}")
                row[f"{algorithm}_seconds"] = time.perf_counter() - start
                ops = {b.spec.key: b.ops for b in built}
                row[algorithm] = ops["lambda"], ops["dynamics"] + ops["jtf"]
                row.setdefault("compile_seconds", None)
                if algorithm == "recursive" and n <= COMPILE_UP_TO:
                    row["compile_seconds"] = _compile_seconds(Path(scratch) / f"chain{n}", package, f"chain{n}")
            # What a controller links: the full set only (--functions dynamics,jtf), at every n.
            options = GenerationOptions(frame="world", functions=("dynamics", "jtf"))
            package = render_package(loaded, build_functions(loaded.chain, options, f"full{n}"), options, f"full{n}")
            row["full_set_compile_seconds"] = _compile_seconds(Path(scratch) / f"full{n}", package, f"full{n}")
            rows.append(row)
            print(f"n = {n}: {row}", file=sys.stderr)
    return rows


def scaling_table(rows: list[dict]) -> str:
    lines = ["| n | Λ ops (recursive) | Λ ops (naive) | Λ, μ, p, Jᵀf ops (recursive) | (naive) | ratio | "
             "generation s | gcc -O2 s | gcc -O2 s, full set |", "|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        naive = r["naive"] or ("-", "-")
        ratio = f"{r['recursive'][1] / naive[1]:.2f}" if r["naive"] else "-"
        compile_s = f"{r['compile_seconds']:.1f}" if r["compile_seconds"] is not None else "-"
        lines.append(f"| {r['n']} | {r['recursive'][0]} | {naive[0]} | {r['recursive'][1]} | {naive[1]} | "
                     f"{ratio} | {r['recursive_seconds']:.1f} | {compile_s} | {r['full_set_compile_seconds']:.1f} |")
    by_n = {r["n"]: r for r in rows}
    if 12 in by_n and 96 in by_n:
        lines.append("")
        lines.append(f"ops(96) / ops(12), full set, recursive: {by_n[96]['recursive'][1] / by_n[12]['recursive'][1]:.1f}. "
                     f"The naive route is traced up to n = {NAIVE_UP_TO} (its cost is cubic).")
    return "\n".join(lines)


def scaling_plot(rows: list[dict], path: Path, label: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = [r["n"] for r in rows]
    naive = [r for r in rows if r["naive"]]
    fig, ax = plt.subplots(figsize=(7, 4.5))
    ax.loglog(n, [r["recursive"][1] for r in rows], "o-", label="recursive (osc-codegen), Λ μ p Jᵀf")
    ax.loglog([r["n"] for r in naive], [r["naive"][1] for r in naive], "s--",
              label="naive (CRBA, Cholesky, J M⁻¹ Jᵀ), Λ μ p Jᵀf")
    ax.loglog(n, [r["recursive"][0] for r in rows], "o:", alpha=0.6, label="recursive, Λ")
    ax.loglog([r["n"] for r in naive], [r["naive"][0] for r in naive], "s:", alpha=0.6, label="naive, Λ")
    ax.set(xlabel="joints n (random serial chains)", ylabel="arithmetic operations", title=f"Operations against n ({label})")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--build", type=Path, default=REPO / "build" / "bench", help="scratch folder (default build/bench)")
    p.add_argument("--flags", choices=sorted(FLAG_SETS), action="append", help="only these flag sets")
    p.add_argument("--scaling", action="store_true", help="also count operations of random chains, n = 6 ... 96")
    p.add_argument("--no-timing", action="store_true", help="skip the timed comparison")
    p.add_argument("--markdown", type=Path, help="write the tables (and the scaling plot beside it)")
    p.add_argument("--results", type=Path, help="print the tables of an earlier run's results.json, time nothing")
    args = p.parse_args()
    sections = [f"Machine: {machine()}.\n"]
    if args.results:
        saved = json.loads(args.results.read_text())
        sections.append(timing_tables(saved["results"], saved["ops"]))
    elif not args.no_timing:
        program, ops = prepare(args.build)
        results = {label: build_and_run(args.build, program, label, FLAG_SETS[label])
                   for label in (args.flags or FLAG_SETS)}
        sections.append(timing_tables(results, ops))
        (args.build / "results.json").write_text(json.dumps({"results": results, "ops": ops}, indent=1))
    if args.scaling:
        rows = scaling()
        sections.append("### Scaling\n\n" + scaling_table(rows))
        if args.markdown:
            plot = args.markdown.parent / "docs" / "scaling.png"
            plot.parent.mkdir(exist_ok=True)
            scaling_plot(rows, plot, machine())
    text = "\n".join(sections)
    print(text)
    if args.markdown:
        args.markdown.write_text(text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
