"""Batch twins (``--batch``): ``NAME_F_batch`` against ``NAME_F``.

Every twin of Panda and UR5 (and of Panda cut into stages, UR5 in float with a payload,
Baxter's two grippers, several task frames, and two MJCF files: a walker whose root body
has three joints, an arm with a ball joint) is compiled with gcc and clang under the
strict flags in the builds of BUILDS and called on 51 robots (not a multiple of any lane
width, so the last group is partial), a singular pose and refused dampings among them.
Each robot's return code must be the scalar function's in the same library; its outputs
must be the scalar function's bit for bit where sin and cos are libm's per lane (the
builds EXACT), and within the bound of vector trigonometry elsewhere
(:func:`_vector_trig_bound`). The scalar functions are compared with Pinocchio by
test_against_pinocchio.py and verify; agreement with them carries that comparison over
to every twin, so this file does not call Pinocchio.
"""

from __future__ import annotations

import ctypes
import shutil
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from osc_codegen.binding import Robot
from osc_codegen.catalog import BY_KEY, FUNCTIONS, GenerationOptions
from osc_codegen.errors import ModelError, OscError, UsageError
from osc_codegen.examples import EXAMPLES
from osc_codegen.lanes import lane_kernel, transpose_stages
from osc_codegen.model import c_identifier, load_robot
from osc_codegen.output import write_folder
from osc_codegen.render import Package, generate_package
from osc_codegen.runtime import STRICT_FLAGS, GeneratedLibrary, compile_shared
from osc_codegen.split import split_function, stage_starts

from helpers import MJCF_BUILDS, mjcf_build

ROBOTS = ("panda", "ur5")
COMPILERS = tuple(c for c in ("gcc", "clang") if shutil.which(c))
#: The builds, by their flags beyond the strict set (NAME is the robot's prefix):
#: native and avx2 (GNU C vectors, glibc's vector sin and cos for that instruction set),
#: sse2 (no -m flag: 16-byte vectors, glibc's SSE variants), exact (sse2 with libm's sin and
#: cos per lane: bit for bit), portable (scalar calls, plain C99) and wide (lanes wider than
#: the instruction set: the portable path). All at -O0, where their C and their arithmetic
#: are what they check, but Panda's exact clang build at -O2, as a product is built. gcc is
#: the slower compiler of the two at -O0, so the larger packages go to clang.
BUILDS = {"native": ("-march=native",), "avx2": ("-mavx2", "-mfma"), "sse2": (), "exact": ("-DNAME_SCALAR_TRIG",),
          "portable": ("-DNAME_PORTABLE",), "wide": ("-DNAME_LANES=64",)}
EXACT = ("exact", "portable", "wide")  # libm's sin and cos: each robot's numbers bit for bit
OPTIMISED = ("panda", "clang", "exact")
#: Panda cut into stages of 1,000 operations: the twins are cut where the scalar functions are.
STAGED = "panda_staged"
#: UR5 again in single precision (twice the lanes) with a runtime payload (one per robot).
FLOAT_PAYLOAD = "ur5_float_payload"
#: Baxter's two grippers (several task frames: a 12-row stack, its long functions in stages).
SEVERAL = "baxter_two_hands"
#: The same in the compact form (compact.py): its twins replay the operations the kernels' calls make.
COMPACT = "baxter_compact"
JOBS = ([(robot, compiler, build) for robot in ROBOTS for compiler in COMPILERS for build in ("native", "avx2", "portable")]
        + [("panda", "gcc", "sse2"), ("panda", "clang", "exact"), ("panda", "clang", "wide"),
           ("ur5", "clang", "exact"), (STAGED, "clang", "exact"), (STAGED, "clang", "avx2"),
           (FLOAT_PAYLOAD, "gcc", "avx2"), (FLOAT_PAYLOAD, "clang", "exact"), (SEVERAL, "clang", "native"),
           ("mjcf_walker", "clang", "exact"), ("mjcf_ball_arm", "gcc", "avx2"), ("mjcf_ball_arm", "clang", "exact"),
           (COMPACT, "clang", "exact")])
VARIANTS = {STAGED: {"stage_operations": 1000}, FLOAT_PAYLOAD: {"real": "float", "payload": True},
            COMPACT: {"form": "compact"}}
BASES = {COMPACT: SEVERAL}  # the example a variant is made from, where its name does not start with it
COUNT = 51  # odd: a partial last group at every lane width
SINGULAR = 5  # the robot at a singular pose (q = 0 straightens Panda's and UR5's wrists)
BAD_DAMPING = {9: 0.0, 10: -1e-3, 11: float("nan"), 12: float("inf")}  # refused by the damped twins


@dataclass(frozen=True)
class Built:
    package: Package
    folder: Path
    libraries: dict[tuple[str, str], GeneratedLibrary]  # (compiler, build) → library
    paths: dict[tuple[str, str], Path]
    rest: np.ndarray  # robot SINGULAR's q: zeros, a ball joint's quaternion the identity


@pytest.fixture(scope="module")
def batch(tmp_path_factory) -> dict[str, Built]:
    """The packages generated once with ``--batch``, compiled in every (compiler, build) of
    JOBS, two at a time."""
    root = tmp_path_factory.mktemp("batch")
    packages = {}
    rests = {}
    for robot in (*ROBOTS, STAGED, FLOAT_PAYLOAD, SEVERAL, COMPACT, *MJCF_BUILDS):
        variant = VARIANTS.get(robot, {})
        if robot in MJCF_BUILDS:  # MuJoCo-style files: a three-joint body, a ball joint
            loaded, options = mjcf_build(robot, batch=True)
        else:
            base = BASES.get(robot, robot)
            example = EXAMPLES[base] if base in EXAMPLES else EXAMPLES[robot.split("_")[0]]
            loaded = load_robot(example.spec())
            options = example.options(batch=True, **variant)
        name = c_identifier(loaded.chain.name) + ("f" if variant.get("real") else "")
        packages[robot] = generate_package(loaded, options, name)
        write_folder(root / robot, packages[robot].files)
        rests[robot] = np.zeros(loaded.chain.nq)
        for i, link in enumerate(loaded.chain.links):
            if link.kind == "ball" and link.ball_axis == 0:
                rests[robot][loaded.chain.q_index(i) + 3] = 1.0

    def compile_one(job):
        robot, compiler, build = job
        name = packages[robot].name
        flags = tuple(flag.replace("NAME", name.upper()) for flag in BUILDS[build])
        flags += ("-O2",) if job == OPTIMISED else ("-O0",)
        return compile_shared(root / robot, name, root / f"{robot}_{compiler}_{build}" / f"lib{name}.so", compiler,
                              (*STRICT_FLAGS, *flags))

    slowest_first = sorted(JOBS, key=lambda job: job != OPTIMISED)
    with ThreadPoolExecutor(max_workers=2) as pool:
        paths = dict(zip(slowest_first, pool.map(compile_one, slowest_first)))
    return {robot: Built(packages[robot], root / robot,
                         {(c, b): GeneratedLibrary(paths[(r, c, b)], packages[robot].manifest)
                          for r, c, b in JOBS if r == robot},
                         {(c, b): paths[(r, c, b)] for r, c, b in JOBS if r == robot}, rests[robot])
            for robot in packages}


def _inputs(entry: dict, count: int, seed: int, rest: np.ndarray | None = None) -> list[np.ndarray]:
    """Random inputs for ``count`` robots, shaped ``(count, *shape)``; robot SINGULAR at q =
    ``rest`` (0) and the robots of BAD_DAMPING with a damping the damped functions refuse."""
    rng = np.random.default_rng(seed)
    values = []
    for a in entry["arguments"]:
        if a["direction"] != "in":
            continue
        if a["name"] == "payload":  # a mass, its centre and a diagonal inertia about it, per robot
            value = np.zeros((count, 10))
            value[:, 0] = rng.uniform(0.0, 3.0, count)
            value[:, 1:4] = rng.uniform(-0.05, 0.05, (count, 3))
            value[:, [4, 7, 9]] = rng.uniform(0.0, 0.01, (count, 3))
        elif a["name"] == "damping":
            value = rng.uniform(1e-5, 1e-2, count)
            for k, d in BAD_DAMPING.items():
                if k < count:
                    value[k] = d
        else:
            value = rng.uniform(-np.pi, np.pi, (count, *a["shape"]))
            if a["name"] == "q" and SINGULAR < count:
                value[SINGULAR] = 0.0 if rest is None else rest
        values.append(value)
    return values


def test_both_compilers_are_available():
    assert COMPILERS == ("gcc", "clang")


#: glibc's bound on its vector sin and cos (libmvec), in ulps; measured here: at most 3.5
#: (double, |x| up to 1e5) and 1.9 (float), against libm's 0.52.
VECTOR_TRIG_ULPS = 4


def _vector_trig_bound(library: GeneratedLibrary, key: str, inputs: list[np.ndarray], k: int,
                       scalar: list[np.ndarray]) -> float:
    """How far robot ``k``'s outputs may lie from the scalar function's with sin and cos of
    VECTOR_TRIG_ULPS ulps: 10 u cond(Omega) eps of the outputs' size (float: cond(Omega) 1e-6),
    cond(Omega) = 1 for a function that does not invert Omega."""
    single = library.manifest.get("real") == "float"
    kappa = 1.0
    if BY_KEY[key].uses_compliance:
        q = inputs[0][k]
        payload = [inputs[1][k]] if library.manifest.get("payload") else []
        _, (omega,) = library.call("omega", q, *payload)
        kappa = float(np.linalg.cond(omega.astype(np.float64)))
    size = max([1.0] + [float(np.max(np.abs(out))) for out in scalar])
    return (kappa * 1e-6 if single else 10 * VECTOR_TRIG_ULPS * kappa * np.finfo(np.float64).eps) * size


@pytest.mark.parametrize("robot, compiler, build", JOBS)
def test_every_twin_agrees_with_its_scalar_function(batch, robot, compiler, build):
    built = batch[robot]
    library = built.libraries[(compiler, build)]
    manifest = built.package.manifest
    assert set(manifest["functions"]) == {spec.key for spec in FUNCTIONS if not spec.needs_contacts}
    for seed, (key, entry) in enumerate(sorted(manifest["functions"].items())):
        inputs = _inputs(entry, COUNT, seed, built.rest)
        codes, outputs = library.call_batch(key, COUNT, *inputs)
        expected_codes = []
        for k in range(COUNT):
            rc, scalar = library.call(key, *[float(v[k]) if v.ndim == 1 else v[k] for v in inputs])
            expected_codes.append(rc)
            names = [a["name"] for a in entry["arguments"] if a["direction"] == "out"]
            if build in EXACT or rc != 0:
                for name, got, want in zip(names, outputs, scalar):
                    assert got[k].tobytes() == want.tobytes(), f"{key}: {name} of robot {k} differs"
                continue
            bound = _vector_trig_bound(library, key, inputs, k, scalar)
            for name, got, want in zip(names, outputs, scalar):
                error = float(np.max(np.abs(got[k].astype(np.float64) - want)))
                assert error <= bound, f"{key}: {name} of robot {k} is {error:.3g} off, more than {bound:.3g}"
        assert codes.tolist() == expected_codes, key
        check = BY_KEY[key].check
        if robot not in (SEVERAL, COMPACT, *MJCF_BUILDS):  # q = 0 is singular for Panda's and UR5's wrists
            assert codes[SINGULAR] == (1 if check == "factor" else 0), key
        if check == "damped":
            assert all(codes[k] == 1 for k in BAD_DAMPING), key
        assert np.count_nonzero(codes) <= COUNT // 5, key  # mostly successes: the outputs compared are numbers


def test_vector_trigonometry_is_on_by_default_and_off_where_asked(batch):
    """The default and -march builds differ from the scalar functions somewhere (glibc's vector
    sin and cos at work); the exact builds never do (checked above)."""
    library = batch["panda"].libraries[("gcc", "avx2")]
    entry = batch["panda"].package.manifest["functions"]["pose"]
    inputs = _inputs(entry, COUNT, 0)
    _, (pos, rot) = library.call_batch("pose", COUNT, *inputs)
    scalar = [library.call("pose", inputs[0][k])[1] for k in range(COUNT)]
    assert any(pos[k].tobytes() != scalar[k][0].tobytes() or rot[k].tobytes() != scalar[k][1].tobytes()
               for k in range(COUNT))
    source = batch["panda"].package.files["panda.c"]
    assert "_ZGVdN4v_sin" in source and "_ZGVeN8v_cos" in source and "PANDA_SCALAR_TRIG" in source


def test_a_staged_twin_is_cut_where_its_scalar_function_is(batch):
    package = batch[STAGED].package
    staged = package.manifest["staged"]
    assert "dynamics" in staged
    source = package.files[f"{package.name}.c"]
    for key in staged:
        kernel = f"{package.name}_{key}_lanes"
        assert f"static void {kernel}(" in source and f"PANDA_STAGE {kernel}1(" in source


@pytest.mark.parametrize("robot", ROBOTS)
@pytest.mark.parametrize("build", ("native", "portable"))
def test_a_twin_reads_and_writes_count_blocks_only_and_accepts_no_status(batch, robot, build):
    """Through ctypes on padded buffers, in the vector and the portable twin: nothing past
    ``count`` blocks changes, ``count <= 0`` returns 0 without touching anything, ``status``
    may be NULL, and the return value counts the failures."""
    built = batch[robot]
    lib = ctypes.CDLL(str(built.paths[("gcc", build)]))  # gcc builds both for both robots
    entry = built.package.manifest["functions"]["lambda_damped"]
    twin = getattr(lib, entry["batch_symbol"])
    twin.restype = ctypes.c_long
    pointer = ctypes.POINTER(ctypes.c_double)
    nq, m = built.package.manifest["nq"], built.package.manifest["task_dim"]
    for count in (0, -3, 1, 3, COUNT):
        used = max(count, 0)
        q = np.full((used + 2, nq), np.nan)  # the two blocks past count would fail their robots if read
        q[:used] = np.random.default_rng(used).uniform(-np.pi, np.pi, (used, nq))
        damping = np.full(used + 2, 1e-3)
        damping[1] = 0.0  # robot 1 (where count > 1) is refused
        out = np.full((used + 2, m * m), 7.0)
        rc = twin(ctypes.c_long(count), q.ctypes.data_as(pointer), damping.ctypes.data_as(pointer),
                  out.ctypes.data_as(pointer), None)
        assert rc == (1 if count > 1 else 0), count
        assert np.all(out[used:] == 7.0), count  # nothing written past count
        assert np.all(np.isfinite(out[:used][[k for k in range(used) if k != 1]]))
        assert count < 2 or np.all(np.isnan(out[1]))


def test_the_manifest_and_header_name_every_twin(batch):
    for robot in ROBOTS:
        package = batch[robot].package
        header = package.files[f"{package.name}.h"]
        assert package.manifest["batch"] is True
        for key, entry in package.manifest["functions"].items():
            assert entry["batch_symbol"] == f"{package.name}_{key}_batch"
            assert f"long {entry['batch_symbol']}(long count, " in header
            assert header.count(f"{entry['batch_symbol']}(") == 1


def test_python_batch_call_equals_stacked_scalar_calls(batch):
    built = batch["panda"]
    robot = Robot(built.libraries[("clang", "exact")])
    rng = np.random.default_rng(3)
    count = 7
    q, qd = rng.uniform(-1.0, 1.0, (count, robot.nq)), rng.uniform(-1.0, 1.0, (count, robot.nv))
    lam, mu, p = robot.dynamics(q, qd)
    m = robot.task_dim
    assert lam.shape == (count, m, m) and mu.shape == (count, m) and p.shape == (count, m)
    for k in range(count):
        one = robot.dynamics(q[k], qd[k])
        for stacked, single in zip((lam, mu, p), one):
            assert stacked[k].tobytes() == single.tobytes()
    damped = robot.lambda_damped(q, 1e-3)  # one damping for every robot
    assert all(damped[k].tobytes() == robot.lambda_damped(q[k], 1e-3).tobytes() for k in range(count))
    a_des = rng.normal(size=(count, m))
    tau = robot.osc(q, qd, a_des)  # tau0 defaults to zeros for every robot
    assert tau.shape == (count, robot.nv)
    assert all(tau[k].tobytes() == robot.osc(q[k], qd[k], a_des[k]).tobytes() for k in range(count))
    q[2] = q[4] = 0.0
    with pytest.raises(OscError, match=r"robot\(s\) 2, 4 of 7"):
        robot.lambda_(q)
    codes, (lam_or_nan,) = robot.batch("lambda", q)
    assert codes.tolist() == [0, 0, 1, 0, 1, 0, 0] and np.all(np.isnan(lam_or_nan[2]))
    assert robot.lambda_(np.zeros((0, robot.nq))).shape == (0, m, m)
    with pytest.raises(ValueError, match="qd must have shape"):
        robot.dynamics(q, qd[:3])
    with pytest.raises(ValueError, match="for many robots"):
        robot.batch("lambda", q[0])


def test_a_folder_without_batch_says_so(generator):
    robot = Robot(generator.example("ur5").library)
    with pytest.raises(UsageError, match="without --batch"):
        robot.dynamics(np.zeros((2, robot.nq)), np.zeros((2, robot.nv)))


def test_refusals():
    with pytest.raises(UsageError, match="batch"):
        GenerationOptions(batch="yes")
    x = ca.SX.sym("x")
    with pytest.raises(ModelError, match="OP_SQRT"):
        lane_kernel(ca.Function("f", [x], [ca.sqrt(x)]))
    y = x
    for k in range(1200):  # long enough to be cut into stages of 1000
        y = y * x + k
    whole = ca.Function("g", [x], [y])
    staged = split_function(whole, 1000)
    assert staged.is_a("MXFunction")
    with pytest.raises(ModelError, match="replays an SX function"):
        lane_kernel(staged)
    kernel = lane_kernel(whole, stage_starts(whole, 1000))
    assert len(kernel.stages) == 3 and kernel.locals == ()  # 2,400 operations in three stages of 800


def _twin_harness(manifest: dict, counts: tuple[int, ...]) -> str:
    """C that calls every twin for each count on heap blocks of exactly count robots' sizes
    (an overrun is a sanitizer error) and prints the number of failures."""
    lines = ["#include <stdio.h>", "#include <stdlib.h>", f'#include "{manifest["name"]}.h"', "int main(void)", "{",
             "  long count, i, failed = 0;", f"  static const long counts[] = {{{', '.join(map(str, counts))}}};",
             "  int c;", f"  for (c = 0; c < {len(counts)}; ++c) {{", "    count = counts[c];"]
    real = "float" if manifest.get("real") == "float" else "double"
    for _, entry in sorted(manifest["functions"].items()):
        names = []
        lines.append("    {")
        for a in entry["arguments"]:
            size = int(np.prod(a["shape"], dtype=int)) or 1
            name = f"x_{a['name']}"
            names.append(name)
            lines.append(f"      {real} *{name} = malloc(sizeof({real}) * {size} * (size_t)count);")
            if a["direction"] == "in":
                value = "1e-3" if a["name"] == "damping" else "0.1 * (double)(i % 17) - 0.8"
                lines.append(f"      for (i = 0; i < {size} * count; ++i) {name}[i] = ({real})({value});")
        lines.append("      int *status = malloc(sizeof(int) * (size_t)count);")
        lines.append(f"      failed += {entry['batch_symbol']}(count, {', '.join(names)}, status);")
        lines += [f"      free({name});" for name in names] + ["      free(status);", "    }"]
    lines += ["  }", '  printf("%ld\\n", failed);', "  return 0;", "}"]
    return "\n".join(lines) + "\n"


#: The most stack a twin's call chain may take at 4 lanes (AVX2, gcc -O2), in bytes, with room
#: for other compilers: docs/generated-c.md's table (UR5's largest 9.6 KB; Panda cut into stages
#: of 1,000 operations, whose work slots are on the stack too, 16.4 KB).
TWIN_STACK = {"ur5": 12 * 1024, STAGED: 24 * 1024}


@pytest.mark.parametrize("robot", sorted(TWIN_STACK))
def test_twins_stack_use_is_static_and_bounded(batch, robot, tmp_path):
    from osc_codegen.verify import stack_usage

    built = batch[robot]
    usage = stack_usage(built.folder, built.package.manifest, tmp_path, flags=BUILDS["avx2"])  # raises on a dynamic frame
    twins = {key: size for key, size in usage.items() if key.endswith("_batch")}
    assert set(twins) == {f"{spec.key}_batch" for spec in FUNCTIONS if not spec.needs_contacts}
    assert max(twins.values()) <= TWIN_STACK[robot], twins


@pytest.mark.parametrize("build", ("avx2", "portable"))
def test_twins_are_clean_under_address_and_undefined_behaviour_sanitizers(batch, build, tmp_path):
    """UR5's twins on blocks of exactly count robots (partial groups included), in the vector
    and the portable path, under gcc's address and undefined-behaviour sanitizers."""
    import subprocess

    package = batch["ur5"].package
    folder = tmp_path / "ur5"
    write_folder(folder, package.files)
    (tmp_path / "harness.c").write_text(_twin_harness(package.manifest, (1, 3, 4, 5, 9)))
    flags = tuple(flag.replace("NAME", "UR5") for flag in BUILDS[build])
    subprocess.run(["gcc", "-std=c99", "-g", "-O0", *flags, "-fsanitize=address,undefined", "-fno-sanitize-recover=all",
                    "-I", str(folder), str(tmp_path / "harness.c"), str(folder / "ur5.c"), "-o", str(tmp_path / "h"),
                    "-lm"], check=True, capture_output=True, text=True)
    run = subprocess.run([str(tmp_path / "h")], capture_output=True, text=True,
                         env={"ASAN_OPTIONS": "detect_leaks=1", "UBSAN_OPTIONS": "print_stacktrace=1"})
    assert run.returncode == 0 and "runtime error" not in run.stderr and "Sanitizer" not in run.stderr, run.stderr
    assert int(run.stdout) >= 0


@pytest.mark.parametrize("lanes", (2, 4, 8, 16))
def test_transpose_stages_transpose_lanes_vectors(lanes):
    rows = [[(row, lane) for lane in range(lanes)] for row in range(lanes)]
    for i, j, first, second in transpose_stages(lanes):
        both = rows[i] + rows[j]
        rows[i], rows[j] = [both[x] for x in first], [both[x] for x in second]
    assert rows == [[(lane, row) for lane in range(lanes)] for row in range(lanes)]
    with pytest.raises(ValueError):
        transpose_stages(lanes + 1)


#: The tile transposition's C on every block size from 1 to three tiles and one: whole
#: tiles, an overlapping last tile, blocks shorter than a tile, entry by entry.
TRANSPOSITION_HARNESS = r"""
#include <stdio.h>
#include <stdlib.h>
#include "%(name)s.c"
int main(void)
{
  int size, k, e, bad = 0;
  for (size = 1; size <= 3 * %(NAME)s_LANES + 1; ++size) {
    int n = %(NAME)s_LANES * size;
    %(real)s *p = malloc(sizeof *p * (size_t)n), *o = malloc(sizeof *o * (size_t)n);
    %(name)s_lanes v[3 * %(NAME)s_LANES + 1];
    for (k = 0; k < n; ++k) { p[k] = (%(real)s)(k + 1); o[k] = -1; }
    %(name)s_load(v, p, size);
    for (k = 0; k < size; ++k)
      for (e = 0; e < %(NAME)s_LANES; ++e) bad += v[k][e] != p[e * size + k];
    %(name)s_store(o, v, size);
    for (k = 0; k < n; ++k) bad += o[k] != p[k];
    free(p);
    free(o);
  }
  printf("%%d\n", bad);
  return 0;
}
"""


@pytest.mark.parametrize("real", ("double", "float"))
def test_the_layout_transposition_moves_every_entry_and_nothing_past_the_blocks(real, tmp_path):
    """The kernels' load and store of LANES robots' blocks, at every lane width AVX2 allows,
    on heap blocks of exactly LANES robots under the address and undefined-behaviour
    sanitizers: each entry lands where it belongs, whatever the block's size."""
    import subprocess

    loaded = load_robot(EXAMPLES["ur5"].spec())
    name = "tiny" + real[0]
    package = generate_package(loaded, GenerationOptions(batch=True, real=real, functions=("jacobian",)), name)
    write_folder(tmp_path / name, package.files)
    harness = tmp_path / "harness.c"
    harness.write_text(TRANSPOSITION_HARNESS % {"name": name, "NAME": name.upper(), "real": real})
    widest = 8 if real == "float" else 4
    for lanes in (w for w in (1, 2, 4, 8) if w <= widest):
        binary = tmp_path / f"h{lanes}"
        subprocess.run(["gcc", "-std=c99", "-g", "-O1", "-mavx2", "-mfma", f"-D{name.upper()}_LANES={lanes}",
                        "-fsanitize=address,undefined", "-fno-sanitize-recover=all", "-I", str(tmp_path / name),
                        str(harness), "-o", str(binary), "-lm"], check=True, capture_output=True, text=True)
        run = subprocess.run([str(binary)], capture_output=True, text=True, env={"ASAN_OPTIONS": "detect_leaks=1"})
        assert run.returncode == 0 and "Sanitizer" not in run.stderr and "runtime error" not in run.stderr, run.stderr
        assert run.stdout.strip() == "0", (lanes, run.stdout)


def test_optimised_twins_compile_without_warnings(tmp_path):
    """gcc at -O2 with AVX sees the layout's load and store at call sites of constant
    sizes, the paths for short blocks included (Baxter's two-hands dynamics: blocks of 144
    and 12 numbers); no loop there may read past a tile (-Waggressive-loop-optimizations
    is on by default, an error under -Werror). The fixture's builds are at -O0, where
    gcc does not look."""
    example = EXAMPLES[SEVERAL]
    options = example.options(batch=True, functions=("dynamics",))
    write_folder(tmp_path, generate_package(load_robot(example.spec()), options, "sev").files)
    compile_shared(tmp_path, "sev", tmp_path / "libsev.so", "gcc", (*STRICT_FLAGS, "-O2", "-mavx2", "-mfma"))
