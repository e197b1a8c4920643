"""The benchmark: generated code (both routes) against Pinocchio in C++, in one process.

    python3 -m pip install -e '.[bench]'
    python3 benchmarks/run.py                 # Panda, UR5, Kinova at -O2 and -O3 -march=native
    python3 benchmarks/run.py --scaling       # operation counts of random chains, n = 6 ... 96
    python3 benchmarks/run.py --markdown BENCHMARKS.md   # also write the tables and the plot
    python3 benchmarks/run.py --tips          # several task frames: ops against k, Talos hands and feet timed
    python3 benchmarks/run.py --batch         # batch twins against scalar calls and Pinocchio (benchmarks/batch.py)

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

``--tips`` (several task frames) counts the operations of ``omega``, ``lambda``
and ``dynamics`` for k = 1 ... 8 task frames on Talos and on random trees (TALOS_TIPS,
TREES), then times Talos hands and feet (4 frames, 24 rows, world frame) against
Pinocchio: ``computeDelassusMatrix`` (4 CONTACT_6D constraints, LOCAL), the same with an
LLT for Λ, the stacked Minv route for Λ, μ, p, and an O(n) route (Delassus, two ``aba``).
With ``--markdown FILE`` the plot goes to ``docs/several_frames.png`` beside FILE.

Timings are not tests: they depend on the machine. The test suite checks operation
counts, which do not drift.
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from common import (  # noqa: E402  (benchmarks/common.py, beside this file)
    INPUTS,
    PIN_DEFINES,
    PIN_ROUTES,
    PROGRAM_HEAD,
    cmeel_prefix,
    joint_lines,
    machine,
    matrix,
    model_source,
    numbers,
    publish,
    se3,
)

from osc_codegen.catalog import GenerationOptions  # noqa: E402
from osc_codegen.examples import EXAMPLES  # noqa: E402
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
#: The flag sets, each for both sides. ISO C and C++ keep gcc from fusing a*b + c into one
#: instruction in the generated code (the default of its GNU modes, and of --flags with
#: -ffp-contract=fast), while Eigen calls FMA intrinsics under -march=native either way.
FLAG_SETS = {"-O2": ("-O2",), "-O3 -march=native": ("-O3", "-march=native"),
             "-O3 -march=native -ffp-contract=fast": ("-O3", "-march=native", "-ffp-contract=fast")}
DEFAULT_FLAG_SETS = ("-O2", "-O3 -march=native")
KEYS = ("lambda", "dynamics")


ROBOT_BLOCK = PIN_ROUTES + r"""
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
        blocks.append(ROBOT_BLOCK % {"robot": robot, "nv": loaded.chain.n, "inputs": INPUTS, "q": numbers(q),
                                     "qpin": numbers(reference.pinocchio_q(x) for x in q), "qd": numbers(qd)})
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
    import tempfile

    from osc_codegen.model import RobotSpec

    from urdfs import random_chain  # the test suite's random chains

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
                                            framing="auto" if algorithm == "recursive" else "urdf")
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


# --- several task frames (--tips) ------------------------------------------------------

#: Talos (talos_full_v2.urdf, floating base, its mimic gripper joints locked as the example
#: does) with k = 1 ... 8 task frames, added in this order. The first four are the
#: talos_hands_feet example (6-D each, 24 rows). Eight 6-D frames would be 48 rows, more
#: than Talos' 36 velocities (34 and the head's 2), so the further four are smaller tasks on
#: bodies several joints from the others: gaze (head pitch and yaw), the torso's height and
#: orientation, the elbows' heights. Every prefix of the list is non-singular at random
#: poses (the smallest singular value of the stacked J over its largest is above 3e-3).
TALOS_TIPS = (("gripper_left_base_link", "all"), ("gripper_right_base_link", "all"), ("left_sole_link", "all"),
              ("right_sole_link", "all"), ("head_2_link", "ry,rz"), ("torso_2_link", "z,rx,ry,rz"),
              ("arm_left_4_link", "z"), ("arm_right_4_link", "z"))
#: Random trees (tests/urdfs.py random_tree, revolute, prismatic and continuous joints):
#: (label, links, seed, floating base). Tips: the chain's end with a 6-D task, then the
#: tree's leaves in file order, each with the first task of TREE_TASKS that keeps the stack
#: non-singular at random poses (a leaf for which none does is skipped).
TREES = (("random tree, 24 links, fixed base", 24, 60, False), ("random tree, 24 links, floating base", 24, 60, True))
TREE_TASKS = ("position", "x,y", "z", "rz")
TIPS_K = range(1, 9)
TIPS_FUNCTIONS = ("omega", "lambda", "dynamics")
#: The timed case: Talos hands and feet, the first four of TALOS_TIPS.
TIPS_TIMED = 4


def _talos_case(k: int):
    """The loaded Talos with the first ``k`` task frames, and its options."""
    from osc_codegen.catalog import parse_task

    tips = TALOS_TIPS[:k]
    spec = replace(EXAMPLES["talos_hands_feet"].spec(), tip=tips[0][0],
                   extra_tips=tuple((tip, ()) for tip, _ in tips[1:]))
    options = GenerationOptions(frame="world", task=parse_task(tips[0][1]),
                                extra_tasks=tuple(parse_task(t) for _, t in tips[1:]), functions=TIPS_FUNCTIONS)
    return load_robot(spec), options, tips


def _conditioned(loaded, options, samples: int = 5) -> bool:
    """The stacked J has full row rank at ``samples`` random poses (relative 1e-6)."""
    reference = Reference.of(loaded, options)
    rng = np.random.default_rng(1)
    for _ in range(samples):
        s = np.linalg.svd(reference.jacobian(reference.random_configuration(rng)), compute_uv=False)
        if s[-1] <= 1e-6 * s[0]:
            return False
    return True


def _tree_cases(urdf: Path, floating: bool):
    """Yield (loaded, options, tips) for k = 1 ... 8 tips of the tree in ``urdf`` (see TREES)."""
    import re

    from osc_codegen.catalog import parse_task
    from osc_codegen.errors import ModelError
    from osc_codegen.functions import _check_task_dimensions
    from osc_codegen.model import RobotSpec

    text = urdf.read_text()
    parents = set(re.findall(r'<parent link="([^"]+)"', text))
    leaves = [link for link in re.findall(r'<link name="(link\d+)"', text) if link not in parents]
    chosen = [("tip", "all")]

    def case(tips):
        loaded = load_robot(RobotSpec(urdf, tips[0][0], free_branches=True, floating_base=floating,
                                      extra_tips=tuple((tip, ()) for tip, _ in tips[1:])))
        options = GenerationOptions(frame="world", task=parse_task(tips[0][1]),
                                    extra_tasks=tuple(parse_task(t) for _, t in tips[1:]), functions=TIPS_FUNCTIONS)
        _check_task_dimensions(loaded.chain, options)
        return loaded, options

    yield (*case(chosen), tuple(chosen))
    for leaf in leaves:
        if len(chosen) == max(TIPS_K):
            break
        for task in TREE_TASKS:
            try:
                loaded, options = case(chosen + [(leaf, task)])
            except ModelError:
                continue
            if _conditioned(loaded, options):
                chosen.append((leaf, task))
                yield loaded, options, tuple(chosen)
                break


def _dense_factor_operations(m: int) -> int:
    """The operations of the LDLᵀ factor and Λ = Ω⁻¹ of a dense symmetric m × m matrix, as
    the generated code forms them (linalg.cholesky, linalg.inverse)."""
    import casadi as ca

    from osc_codegen import linalg, operations

    W = ca.SX.sym("w", m, m)
    W = ca.triu(W) + ca.triu(W, False).T
    return operations.expression_operations(linalg.inverse(linalg.cholesky(W)))


def _count_row(robot: str, loaded, options, tips) -> dict:
    start = time.perf_counter()
    built = build_functions(loaded.chain, options, "tips")
    ops = {b.spec.key: b.ops for b in built}
    row = {"robot": robot, "k": len(tips), "m": options.task_dim, "nv": loaded.chain.nv,
           "tips": [list(t) for t in tips], **{key: ops[key] for key in TIPS_FUNCTIONS},
           "dense_factor": _dense_factor_operations(options.task_dim), "seconds": time.perf_counter() - start}
    print(f"{robot}, k = {row['k']} (m = {row['m']}, nv = {row['nv']}): "
          + ", ".join(f"{key} {row[key]}" for key in TIPS_FUNCTIONS) + f" ({row['seconds']:.0f} s)", file=sys.stderr)
    return row


def tips_counts() -> list[dict]:
    """Operation counts of omega, lambda and dynamics against the number of task frames."""
    import tempfile

    sys.path.insert(0, str(REPO / "tests"))
    from urdfs import random_tree  # the test suite's random trees

    rows = [_count_row("Talos", *_talos_case(k)) for k in TIPS_K]
    with tempfile.TemporaryDirectory() as scratch:
        for label, n, seed, floating in TREES:
            urdf = Path(scratch) / f"tree{n}_{seed}_{int(floating)}.urdf"
            urdf.write_text(random_tree(n, seed, ("revolute", "prismatic", "continuous"), name=f"tree{n}",
                                        floating_root=floating))
            rows += [_count_row(label, *case) for case in _tree_cases(urdf, floating)]
    return rows


def _task_text(tips) -> str:
    return ", ".join(f"`{tip}`" + ("" if task == "all" else f" ({task})") for tip, task in tips)


def tips_counts_table(rows: list[dict]) -> str:
    lines = []
    for robot in dict.fromkeys(r["robot"] for r in rows):
        mine = [r for r in rows if r["robot"] == robot]
        lines.append(f"**{robot}**, tips in order: {_task_text(mine[-1]['tips'])}.\n")
        lines.append("| k | m | nv | `omega` ops | `lambda` ops | `dynamics` ops | factor (`lambda` − `omega`) "
                     "| factor share of `lambda` | dense m×m LDLᵀ + inverse |")
        lines.append("|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
        for r in mine:
            factor = r["lambda"] - r["omega"]
            k = f"{r['k']}¹" if r["k"] == 1 else str(r["k"])
            lines.append(f"| {k} | {r['m']} | {r['nv']} | {r['omega']} | {r['lambda']} | {r['dynamics']} | {factor} | "
                         f"{factor / r['lambda']:.0%} | {r['dense_factor']} |")
        lines.append("")
    lines.append("¹ k = 1 is the single-tip code path (today's route for one frame, with its own "
                 "optimisations: the cheapest compliance columns, the DH-like frames); k ≥ 2 the stacked one "
                 "(recursions.stacked_compliance). nv counts the velocities that move some tip (the "
                 "reduced robot grows as tips are added).")
    return "\n".join(lines)


def tips_plot(rows: list[dict], path: Path, label: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    robots = list(dict.fromkeys(r["robot"] for r in rows))
    fig, axes = plt.subplots(1, len(robots), figsize=(5 * len(robots), 4.2), squeeze=False)
    for ax, robot in zip(axes[0], robots):
        mine = [r for r in rows if r["robot"] == robot]
        k = [r["k"] for r in mine]
        for key, style in (("dynamics", "o-"), ("lambda", "s-"), ("omega", "^-")):
            ax.plot(k, [r[key] for r in mine], style, label=key)
        ax.plot(k, [r["lambda"] - r["omega"] for r in mine], "v--", label="factor (lambda − omega)")
        ax.axvspan(0.6, 1.4, color="0.9", zorder=0)
        ax.annotate("single-tip\npath", (1, 0), xycoords=("data", "axes fraction"), xytext=(0, 4),
                    textcoords="offset points", ha="center", fontsize=7)
        ax.set(xlabel="task frames k", ylabel="arithmetic operations", title=robot, xticks=k)
        twin = ax.secondary_xaxis("top", functions=(lambda x: x, lambda x: x))
        twin.set_xticks(k, [str(r["m"]) for r in mine], fontsize=7)
        twin.set_xlabel("task rows m", fontsize=8)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle(f"Operations against the number of task frames ({label})", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


TIPS_BLOCK = r"""
static void bench_tips_%(robot)s() {
  pinocchio::Model model;
  std::vector<pinocchio::FrameIndex> tips;
  std::vector<pinocchio::JointIndex> tip_joints;
  std::vector<pinocchio::SE3> tip_placements;
  build_tips_%(robot)s(model, tips, tip_joints, tip_placements);
  pinocchio::Data data(model);
  const int n = %(nv)d, nq = %(nq)d, m = %(m)d, k = %(k)d, inputs = %(inputs)d;
  static const double Q[] = {%(q)s};
  static const double QPIN[] = {%(qpin)s};
  static const double QD[] = {%(qd)s};
  static const double QDPIN[] = {%(qdpin)s};
  auto qpin = [&](int i) { return Eigen::Map<const Eigen::VectorXd>(QPIN + i * model.nq, model.nq); };
  auto qdpin = [&](int i) { return Eigen::Map<const Eigen::VectorXd>(QDPIN + i * n, n); };
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(n);
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(m, m);
  Eigen::MatrixXd J(m, n), Jt(6, n), JMinv(m, n), omega(m, m), L(m, m), delassus(m, m), rot(m, m);
  Eigen::VectorXd a(m), h(n), grav(n), mu_pin(m), p_pin(m), aba_v(n), aba_g(n);
  Eigen::LLT<Eigen::MatrixXd> llt(m);
  Eigen::LLT<Eigen::MatrixXd, Eigen::Upper> llt_upper(m);
  std::vector<double> lam(m * m), om(m * m), mu(m), p(m);

  /* Pinocchio's O(n) Delassus matrix: one 6-D rigid constraint per tip, each in its LOCAL frame. */
  std::vector<RigidConstraintModel> contacts;
  std::vector<RigidConstraintData> contact_datas;
  for (int t = 0; t < k; ++t)
    contacts.emplace_back(pinocchio::CONTACT_6D, model, tip_joints[t], tip_placements[t], pinocchio::LOCAL);
  for (auto &c : contacts) contact_datas.emplace_back(c);

  /* J: the tips' frame Jacobians (LOCAL_WORLD_ALIGNED), stacked; after computeJointJacobians. */
  auto stacked_jacobian = [&]() {
    for (int t = 0; t < k; ++t) {
      Jt.setZero();
      pinocchio::getFrameJacobian(model, data, tips[t], pinocchio::LOCAL_WORLD_ALIGNED, Jt);
      J.middleRows(6 * t, 6) = Jt;
    }
  };
  /* The classical accelerations of the tips at q'' = 0 (LOCAL_WORLD_ALIGNED): J' q'. */
  auto bias = [&](int i) {
    pinocchio::forwardKinematics(model, data, qpin(i), qdpin(i), zero);
    for (int t = 0; t < k; ++t)
      a.segment(6 * t, 6) = pinocchio::getFrameClassicalAcceleration(model, data, tips[t],
                                                                     pinocchio::LOCAL_WORLD_ALIGNED).toVector();
  };
  /* computeDelassusMatrix fills the upper triangle of its blocks only (the lower ones keep
     what was there): the full Omega is mirrored, the LLT for Lambda reads the upper triangle. */
  auto pin_delassus = [&](int i) {
    pinocchio::computeDelassusMatrix(model, data, qpin(i), contacts, contact_datas, delassus);
    delassus.triangularView<Eigen::StrictlyLower>() = delassus.transpose().triangularView<Eigen::StrictlyLower>();
  };
  auto pin_delassus_lambda = [&](int i) {
    pinocchio::computeDelassusMatrix(model, data, qpin(i), contacts, contact_datas, delassus);
    llt_upper.compute(delassus);
    L = llt_upper.solve(I);
  };
  auto pin_dynamics = [&](int i) {  /* the stacked Minv route */
    pinocchio::computeMinverse(model, data, qpin(i));
    data.Minv.triangularView<Eigen::StrictlyLower>() = data.Minv.transpose().triangularView<Eigen::StrictlyLower>();
    pinocchio::computeJointJacobians(model, data, qpin(i));
    stacked_jacobian();
    JMinv.noalias() = J * data.Minv;
    omega.noalias() = JMinv * J.transpose();
    llt.compute(omega);
    L = llt.solve(I);
    h = pinocchio::nonLinearEffects(model, data, qpin(i), qdpin(i));
    grav = pinocchio::computeGeneralizedGravity(model, data, qpin(i));
    bias(i);
    mu_pin.noalias() = L * (JMinv * (h - grav) - a);
    p_pin.noalias() = L * (JMinv * grav);
  };
  /* World-aligned blocks of the LOCAL Delassus matrix: rot = diag(R_t, R_t), after kinematics. */
  auto rotation = [&]() {
    rot.setZero();
    for (int t = 0; t < k; ++t) {
      const Eigen::Matrix3d R = data.oMi[tip_joints[t]].rotation() * tip_placements[t].rotation();
      rot.block<3, 3>(6 * t, 6 * t) = R;
      rot.block<3, 3>(6 * t + 3, 6 * t + 3) = R;
    }
  };
  auto pin_aba_dynamics = [&](int i) {  /* O(n) throughout: Delassus, two ABAs, J, J' q' */
    pin_delassus(i);
    pinocchio::computeJointJacobians(model, data, qpin(i));
    stacked_jacobian();
    rotation();
    omega.noalias() = rot * delassus * rot.transpose();
    llt.compute(omega);
    L = llt.solve(I);
    aba_g = pinocchio::aba(model, data, qpin(i), zero, zero);     /* -M^-1 g */
    aba_v = pinocchio::aba(model, data, qpin(i), qdpin(i), zero); /* -M^-1 h */
    bias(i);
    mu_pin.noalias() = L * (J * (aba_g - aba_v) - a);
    p_pin.noalias() = -(L * (J * aba_g));
  };

  /* The generated numbers agree with Pinocchio's before anything is timed. */
  {
    double worst_omega = 0.0, worst_lambda = 0.0, worst_mu = 0.0, worst_p = 0.0, worst_aba = 0.0;
    for (int i = 0; i < inputs; ++i) {
      pin_dynamics(i);
      Eigen::MatrixXd L_ref = L, omega_ref = omega;
      Eigen::VectorXd mu_ref = mu_pin, p_ref = p_pin;
      %(name)s_dynamics(Q + i * nq, QD + i * n, lam.data(), mu.data(), p.data());
      worst_lambda = std::max(worst_lambda, (Eigen::Map<Eigen::MatrixXd>(lam.data(), m, m) - L_ref).norm() / L_ref.norm());
      worst_mu = std::max(worst_mu, (Eigen::Map<Eigen::VectorXd>(mu.data(), m) - mu_ref).norm() / mu_ref.norm());
      worst_p = std::max(worst_p, (Eigen::Map<Eigen::VectorXd>(p.data(), m) - p_ref).norm() / p_ref.norm());
      %(name)s_lambda(Q + i * nq, lam.data());
      worst_lambda = std::max(worst_lambda, (Eigen::Map<Eigen::MatrixXd>(lam.data(), m, m) - L_ref).norm() / L_ref.norm());
      %(name)s_omega(Q + i * nq, om.data());
      Eigen::Map<Eigen::MatrixXd> ours(om.data(), m, m);
      worst_omega = std::max(worst_omega, (ours - omega_ref).norm() / omega_ref.norm());
      pin_delassus(i);
      pinocchio::forwardKinematics(model, data, qpin(i));
      rotation();
      worst_omega = std::max(worst_omega, (ours - rot * delassus * rot.transpose()).norm() / omega_ref.norm());
      pin_delassus_lambda(i);  /* Lambda in the tips' LOCAL frames */
      pinocchio::forwardKinematics(model, data, qpin(i));
      rotation();
      worst_lambda = std::max(worst_lambda, (rot * L * rot.transpose() - L_ref).norm() / L_ref.norm());
      pin_aba_dynamics(i);
      worst_aba = std::max(worst_aba, std::max((L - L_ref).norm() / L_ref.norm(),
                                               std::max((mu_pin - mu_ref).norm() / mu_ref.norm(),
                                                        (p_pin - p_ref).norm() / p_ref.norm())));
    }
    std::printf("{\"robot\": \"%(robot)s\", \"check\": {\"omega\": %%.3e, \"lambda\": %%.3e, \"mu\": %%.3e, "
                "\"p\": %%.3e, \"pin_aba_dynamics\": %%.3e}}\n", worst_omega, worst_lambda, worst_mu, worst_p, worst_aba);
  }

  std::vector<Contender> contenders = {
    {"gen_omega", [&](int i) { %(name)s_omega(Q + i * nq, om.data()); return om[0]; }, {}},
    {"pin_delassus", [&](int i) { pin_delassus(i); return delassus(0, 0); }, {}},
    {"gen_lambda", [&](int i) { %(name)s_lambda(Q + i * nq, lam.data()); return lam[0]; }, {}},
    {"pin_delassus_llt", [&](int i) { pin_delassus_lambda(i); return L(0, 0); }, {}},
    {"gen_dynamics", [&](int i) { %(name)s_dynamics(Q + i * nq, QD + i * n, lam.data(), mu.data(), p.data()); return lam[0] + mu[0] + p[0]; }, {}},
    {"pin_minv_dynamics", [&](int i) { pin_dynamics(i); return L(0, 0) + mu_pin(0) + p_pin(0); }, {}},
    {"pin_aba_dynamics", [&](int i) { pin_aba_dynamics(i); return L(0, 0) + mu_pin(0) + p_pin(0); }, {}},
  };
  time_all("%(robot)s", contenders, inputs);
}
"""


def tips_model_source(robot: str, model, frames: tuple[str, ...]) -> str:
    """C++ that builds ``model`` (any tree, a free-flyer included) with the task frames."""
    lines = [f"static void build_tips_{robot}(pinocchio::Model &model, std::vector<pinocchio::FrameIndex> &tips, "
             "std::vector<pinocchio::JointIndex> &tip_joints, std::vector<pinocchio::SE3> &tip_placements) {"]
    lines += joint_lines(robot, model)
    for t, frame in enumerate(frames):
        f = model.frames[model.getFrameId(frame)]
        lines.append(f"  tip_joints.push_back({f.parentJoint}); tip_placements.push_back({se3(f.placement)});")
        lines.append(f"  tips.push_back(model.addFrame(pinocchio::Frame(\"tip{t}\", tip_joints.back(), "
                     "tip_placements.back(), pinocchio::OP_FRAME)));")
    lines.append(f"  model.gravity.linear(Eigen::Vector3d({matrix(model.gravity.linear)}));")
    lines.append("}")
    return "\n".join(lines)


def prepare_tips(build: Path) -> tuple[str, dict]:
    """Generate Talos hands and feet (omega, lambda, dynamics only); return the C++ program."""
    src = build / "src"
    robot, name = "talos_hands_feet", "talos4"
    loaded, options, tips = _talos_case(TIPS_TIMED)
    assert options.task_dim == 6 * TIPS_TIMED and all(task == "all" for _, task in tips)
    start = time.perf_counter()
    package = generate_package(loaded, options, name)
    print(f"generated {name} in {time.perf_counter() - start:.0f} s", file=sys.stderr)
    folder = src / name
    old = {f.name: f.read_text(encoding="utf-8") for f in folder.iterdir()} if folder.is_dir() else {}
    if old != package.files:  # an unchanged folder keeps its times, so its object is reused
        write_folder(folder, package.files)
    ops = {key: e["ops"] for key, e in package.manifest["functions"].items()}
    reference = Reference.of(loaded, options)
    rng = np.random.default_rng(7)
    q = [reference.random_configuration(rng) for _ in range(INPUTS)]
    qd = [rng.uniform(-2, 2, loaded.chain.nv) for _ in range(INPUTS)]
    block = TIPS_BLOCK % {"robot": robot, "name": name, "nv": loaded.chain.nv, "nq": len(q[0]),
                          "m": options.task_dim, "k": len(tips), "inputs": INPUTS, "q": numbers(q),
                          "qpin": numbers(reference.pinocchio_q(x) for x in q), "qd": numbers(qd),
                          "qdpin": numbers(reference.pinocchio_v(x) for x in qd)}
    model = tips_model_source(robot, loaded.reference, loaded.reference_frames)
    program = (PROGRAM_HEAD % {"includes": f'#include "{name}.h"'} + model + block
               + f"int main() {{\n  bench_tips_{robot}();\n  return 0;\n}}\n")
    return program, ops


def build_and_run_tips(build: Path, program: str, label: str, flags: tuple[str, ...]) -> tuple[list[dict], dict]:
    """Like build_and_run; the generated C's object is reused while its source is unchanged.
    Returns the results and the compile times."""
    prefix = cmeel_prefix()
    out = build / label.replace(" ", "").replace("-", "_")
    out.mkdir(parents=True, exist_ok=True)
    (out / "bench.cpp").write_text(program)
    seconds = {}
    objects, includes = [], []
    for folder in sorted((build / "src").iterdir()):
        source, obj = folder / f"{folder.name}.c", out / f"{folder.name}.o"
        includes.append(f"-I{folder}")
        objects.append(str(obj))
        if obj.is_file() and obj.stat().st_mtime > source.stat().st_mtime:
            print(f"[{label}] {obj} is newer than its source: reused", file=sys.stderr)
            continue
        start = time.perf_counter()
        print(f"[{label}] gcc {' '.join(flags)} on {source.name} ({source.stat().st_size / 1e6:.1f} MB) ...",
              file=sys.stderr)
        subprocess.run(["gcc", "-std=c99", *flags, "-c", str(source), "-I", str(folder), "-o", str(obj)], check=True)
        seconds[f"gcc {folder.name}.c"] = time.perf_counter() - start
    start = time.perf_counter()
    print(f"[{label}] compiling the C++ program with Pinocchio's headers (a few minutes) ...", file=sys.stderr)
    subprocess.run(["g++", "-std=c++17", *flags, "-DNDEBUG", "-Wno-deprecated-declarations",
                    *[f"-D{d}" for d in PIN_DEFINES], f"-I{prefix / 'include'}", f"-I{prefix / 'include' / 'eigen3'}",
                    *includes, str(out / "bench.cpp"), *objects, "-o", str(out / "bench"), "-lm"], check=True)
    seconds["g++ bench.cpp"] = time.perf_counter() - start
    print(f"[{label}] built in {seconds['g++ bench.cpp']:.0f} s; timing ...", file=sys.stderr)
    run = subprocess.run([str(out / "bench")], check=True, capture_output=True, text=True)
    return [json.loads(line) for line in run.stdout.splitlines() if line.startswith("{")], seconds


#: (generated function, Pinocchio's contender, the ratio aimed at, what Pinocchio computes)
TIPS_PAIRS = (("gen_omega", "pin_delassus", 4.0, "`computeDelassusMatrix`, 4 × CONTACT_6D, LOCAL"),
              ("gen_lambda", "pin_delassus_llt", 3.0, "`computeDelassusMatrix` + `LLT` solve of the identity"),
              ("gen_dynamics", "pin_minv_dynamics", 4.0, "the stacked Minv route (see below)"),
              ("gen_dynamics", "pin_aba_dynamics", None, "an O(n) route: Delassus, two `aba`, J, J̇q̇ (see below)"))


def tips_timing_table(results: dict[str, list[dict]], ops: dict, seconds: dict) -> str:
    lines = []
    for label, rows in results.items():
        ns = {r["contender"]: r["ns"] for r in rows if "ns" in r}
        check = next(r["check"] for r in rows if "check" in r)
        lines.append(f"### Talos hands and feet, `{label}`\n")
        lines.append("| generated function | ops | ns | Pinocchio's contender | ns | ratio (Pinocchio / generated) "
                     "| target | met |")
        lines.append("|---|---:|---:|---|---:|---:|---:|---|")
        for ours, theirs, target, what in TIPS_PAIRS:
            key = ours[len("gen_"):]
            ratio = ns[theirs] / ns[ours]
            met = "-" if target is None else ("yes" if ratio >= target else "**no**")
            target_text = "-" if target is None else f"≥ {target:g}×"
            lines.append(f"| `{key}` | {ops[key]} | {ns[ours]:.0f} | {what} | {ns[theirs]:.0f} | {ratio:.2f}× | "
                         f"{target_text} | {met} |")
        lines.append("")
        lines.append("Largest relative difference to Pinocchio on the timed inputs (Frobenius norms): "
                     + ", ".join(f"{k} {v:.1e}" for k, v in check.items()) + ".")
        if label in seconds:
            lines.append("Compile times (wall clock, this machine): "
                         + ", ".join(f"{k} {v:.0f} s" for k, v in seconds[label].items()) + ".")
        lines.append("")
    return "\n".join(lines)


def tips(args) -> list[str]:
    """The --tips mode: operation counts against k, then the timed Talos comparison."""
    sections = []
    rows = tips_counts()
    sections.append("### Operations against the number of task frames\n\n" + tips_counts_table(rows))
    (args.build).mkdir(parents=True, exist_ok=True)
    if args.markdown:
        plot = args.markdown.parent / "docs" / "several_frames.png"
        plot.parent.mkdir(exist_ok=True)
        tips_plot(rows, plot, "world frame; k = 1 is the single-tip path")
    saved = {"counts": rows}
    if not args.no_timing:
        build = args.build / "tips"
        program, ops = prepare_tips(build)
        results, seconds = {}, {}
        for label in (args.flags or ["-O2"]):
            results[label], seconds[label] = build_and_run_tips(build, program, label, FLAG_SETS[label])
        sections.append(tips_timing_table(results, ops, seconds))
        saved.update(results=results, ops=ops, seconds=seconds)
    (args.build / "tips_results.json").write_text(json.dumps(saved, indent=1))
    return sections


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--build", type=Path, default=REPO / "build" / "bench", help="scratch folder (default build/bench)")
    p.add_argument("--flags", choices=sorted(FLAG_SETS), action="append", help="only these flag sets")
    p.add_argument("--scaling", action="store_true", help="also count operations of random chains, n = 6 ... 96")
    p.add_argument("--tips", action="store_true",
                   help="several task frames instead: operation counts against k = 1 ... 8 (Talos, random trees) "
                        "and Talos hands and feet timed against Pinocchio (-O2 unless --flags)")
    p.add_argument("--batch", action="store_true",
                   help="batch twins instead: one batch call against count scalar calls, count = 8 ... 4096, "
                        "Panda, UR5, Kinova (and Panda, UR5 in float), native, AVX2-only and portable builds, "
                        "and Pinocchio per robot (benchmarks/batch.py)")
    p.add_argument("--no-timing", action="store_true", help="skip the timed comparison")
    p.add_argument("--markdown", type=Path,
                   help="write the tables (and the scaling or several-frames plot in docs/ beside it)")
    p.add_argument("--results", type=Path, help="print the tables of an earlier run's results.json, time nothing")
    args = p.parse_args()
    sections = [f"Machine: {machine()}.\n"]
    if args.batch:
        import batch  # benchmarks/batch.py

        saved = json.loads(args.results.read_text()) if args.results else batch.batch(args.build / "batch")
        sections.append(batch.tables(saved))
        if args.markdown:
            path = args.markdown.parent / "docs" / "batch.png"
            path.parent.mkdir(parents=True, exist_ok=True)
            batch.plot(saved, path, machine())
    elif args.tips:
        sections += tips(args)
    elif args.results:
        saved = json.loads(args.results.read_text())
        sections.append(timing_tables(saved["results"], saved["ops"]))
    elif not args.no_timing:
        program, ops = prepare(args.build)
        results = {label: build_and_run(args.build, program, label, FLAG_SETS[label])
                   for label in (args.flags or DEFAULT_FLAG_SETS)}
        sections.append(timing_tables(results, ops))
        (args.build / "results.json").write_text(json.dumps({"results": results, "ops": ops}, indent=1))
    if args.scaling and not args.tips:
        rows = scaling()
        sections.append("### Scaling\n\n" + scaling_table(rows))
        if args.markdown:
            plot = args.markdown.parent / "docs" / "scaling.png"
            plot.parent.mkdir(exist_ok=True)
            scaling_plot(rows, plot, machine())
    publish("\n".join(sections), args.markdown)
    return 0


if __name__ == "__main__":
    sys.exit(main())
