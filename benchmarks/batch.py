"""``python3 benchmarks/run.py --batch``: batch twins against scalar calls, and Pinocchio per robot.

For Panda, UR5 and Kinova (double) and Panda and UR5 (``--real float``) it generates a
``--batch`` package, and for each build (BUILDS: native, AVX2 only, portable) compiles
them with gcc into one C program that times, for ``lambda`` and ``dynamics`` and each
count of COUNTS, one batch call against ``count`` scalar calls on the same arrays,
alternately, round after round (median of ROUNDS), in ns per robot. Each sample covers
at least SAMPLE_ROBOTS robots (a count of 8 is called repeatedly). The same program times
each double batch against its float twin alternately too (the float target is a ratio of
two batch calls). A second program times the layout's transposition alone: the kernels'
own load and store of a group's blocks (from a one-function package of the same robot,
real type and lane width, whose helpers are the same C), for each package's ``dynamics``.
Pinocchio's C++ (``pin_lambda``, ``pin_dynamics`` of run.py, per robot) is timed in a
second program with the native flags.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import common  # benchmarks/common.py, beside this file
import numpy as np

from osc_codegen.catalog import GenerationOptions
from osc_codegen.examples import EXAMPLES
from osc_codegen.model import load_robot
from osc_codegen.output import write_folder
from osc_codegen.reference import Reference
from osc_codegen.render import generate_package

#: (package name, example, real type)
PACKAGES = (("panda", "panda", "double"), ("ur5", "ur5", "double"), ("kinova", "kinova", "double"),
            ("pandaf", "panda", "float"), ("ur5f", "ur5", "float"))
BUILDS = {"native": ("-O3", "-march=native"), "AVX2": ("-O3", "-mavx2", "-mfma"),
          "portable": ("-O3", "-march=native", "-DPORTABLE")}
COUNTS = (8, 64, 1024, 4096)
KEYS = ("lambda", "dynamics")
ROUNDS = 31
SAMPLE_ROBOTS = 8192

PROGRAM_HEAD = r"""
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
%(includes)s

/* The build's lane width in doubles, as the generated twins choose it by default. */
#if defined(__AVX512F__)
#define WIDTH 8
#elif defined(__AVX__)
#define WIDTH 4
#else
#define WIDTH 2
#endif

static double now(void)
{
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static int compare(const void *a, const void *b)
{
  double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

static double median(double *x, int n)
{
  qsort(x, (size_t)n, sizeof *x, compare);
  return x[n / 2];
}

static void *block(long count, long size, size_t bytes)
{
  return calloc((size_t)(count * size), bytes);
}

static void fill(double *x, long n, double scale)
{
  long k;
  for (k = 0; k < n; ++k) x[k] = scale * (2.0 * rand() / RAND_MAX - 1.0);
}

static void fillf(float *x, long n, double scale)
{
  long k;
  for (k = 0; k < n; ++k) x[k] = (float)(scale * (2.0 * rand() / RAND_MAX - 1.0));
}

/* Opaque to the optimiser: keeps the copies below from being deleted. */
void keep(void *p);
void keep(void *p) { (void)p; }
"""

#: Two ways of computing the same robots' outputs, alternated round after round: the median
#: ns per robot of each and of the per-round ratio first / second.
ALTERNATE = r"""
static void %(fn)s(long count)
{
  double first[%(rounds)d], second[%(rounds)d], ratio[%(rounds)d];
  long reps = count >= %(sample)d ? 1 : %(sample)d / count, r;
  int round;
  int *status = calloc((size_t)count, sizeof(int));
%(declare)s
  srand(7);
%(fill)s
  for (round = 0; round < %(rounds)d; ++round) {
    double t0 = now(), t1, t2;
    for (r = 0; r < reps; ++r) %(first)s;
    t1 = now();
    for (r = 0; r < reps; ++r) %(second)s;
    t2 = now();
    first[round] = (t1 - t0) / (double)(reps * count);
    second[round] = (t2 - t1) / (double)(reps * count);
    ratio[round] = (t1 - t0) / (t2 - t1);
  }
  printf("{%(label)s, \"count\": %%ld, \"%(first_name)s\": %%.2f, \"%(second_name)s\": %%.2f, \"ratio\": %%.3f}\n",
         count, 1e9 * median(first, %(rounds)d), 1e9 * median(second, %(rounds)d), median(ratio, %(rounds)d));
  free(status);
%(free)s
}
"""

#: The layout's transposition alone: the kernels' own load of a group's input blocks into one
#: vector per entry and store of its output blocks, for one function's sizes, with the build's
#: lane width: what the robot-major layout costs per robot.
TRANSPOSE = r"""
static void transpose_%(package)s(long count)
{
  enum { LANES = %(TINY)s_LANES };
  static %(tiny)s_lanes v[%(largest)d];
%(declare)s
  double t[%(rounds)d];
  long reps = count >= %(sample)d ? 1 : %(sample)d / count, first, r;
  int round;
  for (round = 0; round < %(rounds)d; ++round) {
    double t0 = now();
    for (r = 0; r < reps; ++r) {
      for (first = 0; first < count; first += LANES) {
%(load)s
        keep(v);
%(store)s
      }
    }
    t[round] = (now() - t0) / (double)(reps * count);
  }
  printf("{\"package\": \"%(package)s\", \"transpose\": %%.2f, \"count\": %%ld}\n", 1e9 * median(t, %(rounds)d), count);
%(free)s
}
"""

def _generate(src: Path) -> dict[str, dict]:
    """The packages of PACKAGES in src/, and beside each a one-function package of the same
    robot and real type (``<name>t``) whose load and store the transposition program times."""
    manifests = {}
    for name, example, real in PACKAGES:
        loaded = load_robot(EXAMPLES[example].spec())
        package = generate_package(loaded, GenerationOptions(frame="world", real=real, batch=True), name)
        write_folder(src / name, package.files)
        manifests[name] = package.manifest
        tiny = generate_package(loaded, GenerationOptions(frame="world", real=real, batch=True, functions=("jacobian",)),
                                name + "t")
        write_folder(src / (name + "t"), tiny.files)
    return manifests


def _sizes(entry: dict) -> dict[str, int]:
    return {a["name"]: int(np.prod(a["shape"], dtype=int)) for a in entry["arguments"]}


def _arrays(entry: dict, real: str, suffix: str = "") -> tuple[str, str, str]:
    """Declarations, random inputs and frees of one function's arrays (``q`` + suffix) for count robots."""
    sizes = _sizes(entry)
    filler = "fillf" if real == "float" else "fill"
    names = [(a["name"] + suffix, sizes[a["name"]], a["direction"]) for a in entry["arguments"]]
    declare = "\n".join(f"  {real} *{n} = block(count, {size}, sizeof({real}));" for n, size, _ in names)
    fill = "\n".join(f"  {filler}({n}, count * {size}, 3.14159);" for n, size, d in names if d == "in")
    return declare, fill, "\n".join(f"  free({n});" for n, _, _ in names)


def _timing(name: str, key: str, entry: dict, real: str) -> str:
    """One batch call against count scalar calls on the same arrays."""
    sizes = _sizes(entry)
    declare, fill, free = _arrays(entry, real)
    scalar = ", ".join(f"{a['name']} + i * {sizes[a['name']]}" for a in entry["arguments"])
    batch = ", ".join(a["name"] for a in entry["arguments"])
    return ALTERNATE % {
        "fn": f"time_{name}_{key}", "label": f'\\"package\\": \\"{name}\\", \\"key\\": \\"{key}\\"',
        "rounds": ROUNDS, "sample": SAMPLE_ROBOTS, "declare": declare, "fill": fill, "free": free,
        "first": f"for (long i = 0; i < count; ++i) {name}_{key}({scalar})", "first_name": "scalar",
        "second": f"{name}_{key}_batch(count, {batch}, status)", "second_name": "batch",
    }


def _pair(double: str, single: str, key: str, entry_double: dict, entry_float: dict) -> str:
    """One double batch call against its float twin's on the same states."""
    declare_d, fill_d, free_d = _arrays(entry_double, "double")
    declare_f, fill_f, free_f = _arrays(entry_float, "float", "_f")
    return ALTERNATE % {
        "fn": f"pair_{double}_{key}", "label": f'\\"pair\\": \\"{double}/{single}\\", \\"key\\": \\"{key}\\"',
        "rounds": ROUNDS, "sample": SAMPLE_ROBOTS, "declare": declare_d + "\n" + declare_f,
        "fill": fill_d + "\n" + fill_f, "free": free_d + "\n" + free_f,
        "first": f"{double}_{key}_batch(count, {', '.join(a['name'] for a in entry_double['arguments'])}, status)",
        "first_name": "double",
        "second": f"{single}_{key}_batch(count, {', '.join(a['name'] + '_f' for a in entry_float['arguments'])}, status)",
        "second_name": "float",
    }


def _pairs() -> list[tuple[str, str]]:
    """(double package, float package) of the same robot."""
    return [(d, f) for d, e, r in PACKAGES if r == "double" for f, e2, r2 in PACKAGES if r2 == "float" and e2 == e]


def _transpose(name: str, entry: dict, real: str) -> str:
    """The transposition of one group of ``dynamics``' blocks, by the one-function package's helpers."""
    tiny = name + "t"
    size_of = _sizes(entry)
    sizes = [(a["name"], a["direction"], size_of[a["name"]]) for a in entry["arguments"]]
    declare = "\n".join(f"  {real} *{n} = block(count + LANES, {size}, sizeof({real}));" for n, _, size in sizes)
    load = "\n".join(f"        {tiny}_load(v, {n} + first * {size}, {size});" for n, d, size in sizes if d == "in")
    store = "\n".join(f"        {tiny}_store({n} + first * {size}, v, {size});" for n, d, size in sizes if d == "out")
    return TRANSPOSE % {"package": name, "tiny": tiny, "TINY": tiny.upper(), "rounds": ROUNDS, "sample": SAMPLE_ROBOTS,
                        "largest": max(size for _, _, size in sizes), "declare": declare, "load": load,
                        "store": store, "free": "\n".join(f"  free({n});" for n, _, _ in sizes)}


def _program(manifests: dict[str, dict]) -> str:
    includes = "\n".join(f'#include "{name}.h"' for name in manifests)
    bodies, calls = [], []
    for name, _, real in PACKAGES:
        functions = manifests[name]["functions"]
        for key in KEYS:
            bodies.append(_timing(name, key, functions[key], real))
            calls += [f"  time_{name}_{key}({count});" for count in COUNTS]
    for double, single in _pairs():
        for key in KEYS:
            bodies.append(_pair(double, single, key, manifests[double]["functions"][key],
                                manifests[single]["functions"][key]))
            calls += [f"  pair_{double}_{key}({count});" for count in COUNTS]
    main = "int main(void)\n{\n" + "\n".join(calls) + "\n  return 0;\n}\n"
    return PROGRAM_HEAD % {"includes": includes} + "".join(bodies) + main


def _transposition_programs(manifests: dict[str, dict]) -> dict[str, str]:
    """Per package, a translation unit holding its one-function package's C (the helpers are
    static; CasADi's C is one package per translation unit)."""
    programs = {}
    for name, _, real in PACKAGES:
        body = _transpose(name, manifests[name]["functions"]["dynamics"], real)
        main = "int main(void)\n{\n" + "\n".join(f"  transpose_{name}({count});" for count in COUNTS) + "\n  return 0;\n}\n"
        programs[name] = PROGRAM_HEAD % {"includes": f'#include "{name}t.c"'} + body + main
    return programs


def _build_and_run(src: Path, out: Path, programs: tuple[str, dict[str, str]], label: str,
                   flags: tuple[str, ...]) -> list[dict]:
    out.mkdir(parents=True, exist_ok=True)
    program, transposition = programs
    (out / "batch.c").write_text(program)
    names = [name for name, _, _ in PACKAGES]

    def compile_one(name: str) -> str:
        obj = out / f"{name}.o"
        defines = [f"-D{name.upper()}_PORTABLE" if flag == "-DPORTABLE" else flag for flag in flags]
        subprocess.run(["gcc", "-std=c99", *defines, "-c", str(src / name / f"{name}.c"), "-o", str(obj)], check=True)
        return str(obj)

    start = time.perf_counter()
    print(f"[batch {label}] compiling {len(names)} packages ...", file=sys.stderr)
    with ThreadPoolExecutor(max_workers=2) as pool:
        objects = list(pool.map(compile_one, names))
    plain = [flag for flag in flags if flag != "-DPORTABLE"]
    subprocess.run(["gcc", "-std=c99", *plain, *[f"-I{src / name}" for name in names], str(out / "batch.c"),
                    *objects, "-o", str(out / "batch"), "-lm"], check=True)
    programs_run = [out / "batch"]
    if "-DPORTABLE" not in flags:  # the portable twins transpose nothing: they call the scalar functions
        for name, text in transposition.items():
            (out / f"transpose_{name}.c").write_text(text)
            subprocess.run(["gcc", "-std=c99", *plain, f"-I{src / (name + 't')}", str(out / f"transpose_{name}.c"),
                            "-o", str(out / f"transpose_{name}"), "-lm"], check=True)
            programs_run.append(out / f"transpose_{name}")
    print(f"[batch {label}] built in {time.perf_counter() - start:.0f} s; timing ...", file=sys.stderr)
    results = []
    for binary in programs_run:
        run = subprocess.run([str(binary)], check=True, capture_output=True, text=True)
        results += [json.loads(line) for line in run.stdout.splitlines() if line.startswith("{")]
    return results


PIN_BLOCK = common.PIN_ROUTES + r"""
  std::vector<Contender> contenders = {
    {"pin_lambda", [&](int i) { Matrix6 L; pin_lambda(i, L); return L(0, 0); }, {}},
    {"pin_dynamics", [&](int i) { Matrix6 L; Vector6 m, g; pin_dynamics(i, L, m, g); return L(0, 0) + m(0) + g(0); }, {}},
  };
  time_all("%(robot)s", contenders, inputs);
}
"""


def _pinocchio(out: Path) -> list[dict]:
    """Pinocchio's routes per robot (run.py's), natively, on 64 random states of each robot."""
    robots = sorted({example for _, example, _ in PACKAGES}, key=[p[1] for p in PACKAGES].index)
    models, blocks = [], []
    for robot in robots:
        loaded = load_robot(EXAMPLES[robot].spec())
        reference = Reference.of(loaded, GenerationOptions())
        rng = np.random.default_rng(7)
        q = [reference.random_configuration(rng) for _ in range(common.INPUTS)]
        qd = [rng.uniform(-2, 2, loaded.chain.n) for _ in range(common.INPUTS)]
        models.append(common.model_source(robot, loaded.reference, loaded.reference_frame))
        blocks.append(PIN_BLOCK % {"robot": robot, "nv": loaded.chain.n, "inputs": common.INPUTS, "q": common.numbers(q),
                                   "qpin": common.numbers(reference.pinocchio_q(x) for x in q),
                                   "qd": common.numbers(qd)})
    main = "int main() {\n" + "".join(f"  bench_{r}();\n" for r in robots) + "  return 0;\n}\n"
    program = common.PROGRAM_HEAD % {"includes": ""} + "\n".join(models) + "\n".join(blocks) + main
    out.mkdir(parents=True, exist_ok=True)
    (out / "pin.cpp").write_text(program)
    prefix = common.cmeel_prefix()
    print("[batch] compiling Pinocchio's program (a few minutes) ...", file=sys.stderr)
    subprocess.run(["g++", "-std=c++17", *BUILDS["native"], "-DNDEBUG", "-Wno-deprecated-declarations",
                    *[f"-D{d}" for d in common.PIN_DEFINES], f"-I{prefix / 'include'}",
                    f"-I{prefix / 'include' / 'eigen3'}", str(out / "pin.cpp"), "-o", str(out / "pin")], check=True)
    run = subprocess.run([str(out / "pin")], check=True, capture_output=True, text=True)
    return [json.loads(line) for line in run.stdout.splitlines() if line.startswith("{")]


def batch(build: Path, builds: list[str] | None = None, pinocchio: bool = True) -> dict:
    """Generate, build and time everything; the results as saved in ``batch_results.json``."""
    src = build / "src"
    manifests = _generate(src)
    programs = (_program(manifests), _transposition_programs(manifests))
    results = {label: _build_and_run(src, build / label, programs, label, BUILDS[label])
               for label in (builds or BUILDS)}
    ops = {name: {key: manifests[name]["functions"][key]["ops"] for key in KEYS} for name in manifests}
    saved = {"results": results, "ops": ops, "pinocchio": _pinocchio(build / "pin") if pinocchio else []}
    (build / "batch_results.json").write_text(json.dumps(saved, indent=1))
    return saved


def _label(name: str) -> str:
    example = next(e for n, e, _ in PACKAGES if n == name)
    real = next(r for n, _, r in PACKAGES if n == name)
    return example + (" (float)" if real == "float" else "")


def tables(saved: dict) -> str:
    """Markdown: per build, batch ns per robot and its ratio to scalar calls, per count; then
    float against double, the transposition, and Pinocchio per robot."""
    lines = []
    pin = {(r["robot"], r["contender"].removeprefix("pin_")): r["ns"] for r in saved.get("pinocchio", [])}
    for label, rows in saved["results"].items():
        timed = {(r["package"], r["key"], r["count"]): r for r in rows if "package" in r and "key" in r}
        lines += [f"#### Build: {label} (`gcc {' '.join(BUILDS[label])}`)", "",
                  "ns per robot, batch (its speed-up over scalar calls on the same arrays); scalar calls "
                  "at 1024; Pinocchio's C++ per robot (native flags).", "",
                  "| robot | function | " + " | ".join(f"count {c}" for c in COUNTS) + " | scalar | Pinocchio |",
                  "|---" * (len(COUNTS) + 4) + "|"]
        for name, example, _ in PACKAGES:
            for key in KEYS:
                cells = [f"{timed[(name, key, c)]['batch']:.0f} ({timed[(name, key, c)]['scalar'] / timed[(name, key, c)]['batch']:.2f}×)"
                         for c in COUNTS]
                p = pin.get((example, key))
                lines.append(f"| {_label(name)} | `{key}` | " + " | ".join(cells)
                             + f" | {timed[(name, key, 1024)]['scalar']:.0f} | " + (f"{p:.0f}" if p else "–") + " |")
        lines.append("")
        paired = {(r["pair"], r["key"], r["count"]): r["ratio"] for r in rows if "pair" in r}
        if paired:
            lines += ["Float batch against double batch (time of the double batch call over its float twin's, "
                      "the two alternated in each round, median):", "",
                      "| robot | function | " + " | ".join(f"count {c}" for c in COUNTS) + " |",
                      "|---" * (len(COUNTS) + 2) + "|"]
            for d, f in _pairs():
                for key in KEYS:
                    lines.append(f"| {_label(d)} | `{key}` | " + " | ".join(
                        f"{paired[(f'{d}/{f}', key, c)]:.2f}×" for c in COUNTS) + " |")
            lines.append("")
        copies = {(r["package"], r["count"]): r["transpose"] for r in rows if "transpose" in r}
        if label == "portable":  # scalar calls on the blocks where they lie: nothing is transposed
            continue
        lines += ["The layout's transposition alone (the kernels' load of `dynamics`' input blocks into vectors "
                  "and store of its outputs, tile by tile), "
                  "ns per robot, and its share of the batch call:", "",
                  "| robot | " + " | ".join(f"count {c}" for c in COUNTS) + " |", "|---" * (len(COUNTS) + 1) + "|"]
        for name, _, _ in PACKAGES:
            lines.append(f"| {_label(name)} | " + " | ".join(
                f"{copies[(name, c)]:.1f} ({100 * copies[(name, c)] / timed[(name, 'dynamics', c)]['batch']:.0f}%)"
                for c in COUNTS) + " |")
        lines.append("")
    return "\n".join(lines)


def plot(saved: dict, path: Path, machine: str) -> None:
    """ns per robot against count, log-log: Panda and UR5, each build's batch, scalar calls, Pinocchio."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    pin = {(r["robot"], r["contender"].removeprefix("pin_")): r["ns"] for r in saved.get("pinocchio", [])}
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), sharey=True)
    for ax, key in zip(axes, KEYS):
        for name, colour in (("panda", "C0"), ("ur5", "C1")):
            for (label, rows), style in zip(saved["results"].items(), ("-", "--", ":")):
                timed = {r["count"]: r for r in rows if r.get("package") == name and r.get("key") == key}
                ax.plot(COUNTS, [timed[c]["batch"] for c in COUNTS], style, color=colour, marker="o",
                        label=f"{name} batch, {label}")
            rows = saved["results"].get("native") or next(iter(saved["results"].values()))
            timed = {r["count"]: r for r in rows if r.get("package") == name and r.get("key") == key}
            ax.plot(COUNTS, [timed[c]["scalar"] for c in COUNTS], "-", color=colour, alpha=0.35, linewidth=4,
                    label=f"{name} scalar calls")
            if (name, key) in pin:
                ax.axhline(pin[(name, key)], color=colour, linestyle="-.", linewidth=1, label=f"{name} Pinocchio C++")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("robots per call (count)")
        ax.set_title(f"`{key}`")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("ns per robot")
    axes[1].legend(fontsize=7, loc="upper right")
    fig.suptitle(f"Batch twins against scalar calls ({machine})", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
