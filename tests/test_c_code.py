"""The generated C as a product: strict compilers, symbols, a plain-C caller, CMake."""

from __future__ import annotations

import json
import shutil
import subprocess

import numpy as np
import pytest

from osc_codegen.catalog import FUNCTIONS
from osc_codegen.runtime import STRICT_FLAGS, GeneratedLibrary, compile_shared

from helpers import COMPACT, REPO, ROBOTS, STAGED

COMPILERS = [c for c in ("gcc", "clang") if shutil.which(c)]
C_ROBOTS = (*ROBOTS, STAGED, COMPACT)  # the C's own checks also run on functions cut into stages, and compact
LIBM = {"sin", "cos", "sqrt", "sincos"}


def _object(generator, robot, compiler, tmp_path):
    g = generator.example(robot)
    obj = tmp_path / f"{robot}_{compiler}.o"
    subprocess.run([compiler, *STRICT_FLAGS, "-O2", "-c", str(g.folder / f"{g.package.name}.c"),
                    "-o", str(obj)], check=True, capture_output=True, text=True)
    return g, obj


def _symbols(obj, *flags):
    out = subprocess.run(["nm", *flags, str(obj)], check=True, capture_output=True, text=True).stdout
    return [line.split() for line in out.splitlines() if line.strip()]


def test_both_compilers_are_available():
    assert COMPILERS == ["gcc", "clang"], "the README's set-up installs clang; the suite needs both"


@pytest.mark.parametrize("compiler", COMPILERS)
@pytest.mark.parametrize("robot", C_ROBOTS)
def test_compiles_cleanly_under_strict_flags(generator, robot, compiler, tmp_path):
    _object(generator, robot, compiler, tmp_path)  # -Werror: any warning fails


@pytest.mark.parametrize("batch", [(), ("--batch",)], ids=["scalar", "batch"])
def test_a_subset_without_a_factor_compiles_cleanly(batch, tmp_path):
    """The factor check and the NaN filler are emitted only where a function calls them
    (``-Wunused-function`` under ``-Werror`` otherwise)."""
    from osc_codegen.cli import main

    out = tmp_path / "ur5"
    assert main(["--example", "ur5", "--out", str(out), "--functions", "omega,pose", "--quiet", *batch]) == 0
    for compiler in COMPILERS:
        subprocess.run([compiler, *STRICT_FLAGS, "-c", str(out / "ur5.c"), "-o", str(tmp_path / f"{compiler}.o")],
                       check=True)


@pytest.mark.parametrize("robot", C_ROBOTS)
def test_only_the_api_functions_are_external(generator, robot, tmp_path):
    g, obj = _object(generator, robot, "gcc", tmp_path)
    defined = {s[-1] for s in _symbols(obj, "-g", "--defined-only")}
    assert defined == {f"{g.package.name}_{k}" for k in g.package.manifest["functions"]}


@pytest.mark.parametrize("robot", C_ROBOTS)
def test_only_sin_cos_sqrt_are_needed_from_outside(generator, robot, tmp_path):
    _, obj = _object(generator, robot, "gcc", tmp_path)
    undefined = {s[-1] for s in _symbols(obj, "-u")}
    assert undefined <= LIBM, undefined - LIBM


@pytest.mark.parametrize("robot", C_ROBOTS)
def test_no_writable_static_data(generator, robot, tmp_path):
    _, obj = _object(generator, robot, "gcc", tmp_path)
    writable = [s for s in _symbols(obj) if len(s) >= 2 and s[-2] in "bBdDgGsSC"]
    assert writable == []


CALLER = r"""
#include <stdio.h>
#include "{name}.h"
int main(void) {{
  double q[{NAME}_NQ], qd[{NAME}_NV], f[{NAME}_TASK_DIM], tau[{NAME}_NV];
  double lambda[{NAME}_TASK_DIM * {NAME}_TASK_DIM], mu[{NAME}_TASK_DIM], p[{NAME}_TASK_DIM];
  int k, rc = 0;
  for (k = 0; k < {NAME}_NQ; ++k) q[k] = 0.1 * (k + 1) - 0.35;
  for (k = 0; k < {NAME}_NV; ++k) qd[k] = 0.2 * k - 0.5;
  for (k = 0; k < {NAME}_TASK_DIM; ++k) f[k] = k + 1.0;
  rc |= {name}_dynamics(q, qd, lambda, mu, p);
  rc |= {name}_jtf(q, f, tau);
  for (k = 0; k < {NAME}_TASK_DIM * {NAME}_TASK_DIM; ++k) printf("%.17g\n", lambda[k]);
  for (k = 0; k < {NAME}_TASK_DIM; ++k) printf("%.17g\n", mu[k]);
  for (k = 0; k < {NAME}_TASK_DIM; ++k) printf("%.17g\n", p[k]);
  for (k = 0; k < {NAME}_NV; ++k) printf("%.17g\n", tau[k]);
  return rc;
}}
"""


@pytest.mark.parametrize("robot", ROBOTS)
def test_plain_c_caller_needs_only_the_two_files(generator, robot, tmp_path):
    g = generator.example(robot)
    name = g.package.name
    for suffix in (".h", ".c"):
        shutil.copy(g.folder / f"{name}{suffix}", tmp_path)
    (tmp_path / "main.c").write_text(CALLER.format(name=name, NAME=name.upper()))
    exe = tmp_path / "caller"
    subprocess.run(["gcc", *STRICT_FLAGS, "-O2", "main.c", f"{name}.c", "-o", str(exe), "-lm"],
                   cwd=tmp_path, check=True, capture_output=True, text=True)
    run = subprocess.run([str(exe)], capture_output=True, text=True)
    assert run.returncode == 0
    printed = np.array([float(v) for v in run.stdout.split()])
    n = g.library.nq
    q = 0.1 * (np.arange(n) + 1) - 0.35
    qd = 0.2 * np.arange(n) - 0.5
    ref = g.reference.values(q, qd)
    tau = g.reference.jacobian(q).T @ (np.arange(6) + 1.0)
    expected = np.concatenate([ref.lambda_.ravel(order="F"), ref.mu, ref.p, tau])
    np.testing.assert_allclose(printed, expected, rtol=1e-8, atol=1e-8 * np.abs(expected).max())


@pytest.mark.parametrize("robot", ROBOTS)
def test_clang_build_gives_the_same_numbers(generator, robot, tmp_path):
    g = generator.example(robot)
    assert "clang" in COMPILERS
    clang = GeneratedLibrary(compile_shared(g.folder, g.package.name, tmp_path / "clang.so", "clang"), g.package.manifest)
    rng = np.random.default_rng(9)
    for _ in range(50):
        q = g.reference.random_configuration(rng)
        qd = rng.normal(size=g.library.nv)
        rc_gcc, out_gcc = g.library.call("dynamics", q, qd)
        rc_clang, out_clang = clang.call("dynamics", q, qd)
        assert rc_gcc == rc_clang
        for a, b in zip(out_gcc, out_clang):
            np.testing.assert_allclose(a, b, rtol=1e-11, atol=1e-11 * np.abs(a).max())


def test_cmake_builds_the_static_library(generator, tmp_path):
    g = generator.example("ur5")
    build = tmp_path / "build"
    subprocess.run(["cmake", "-S", str(g.folder), "-B", str(build), "-DCMAKE_C_FLAGS=-Wall -Wextra -Werror"],
                   check=True, capture_output=True, text=True)
    subprocess.run(["cmake", "--build", str(build)], check=True, capture_output=True, text=True)
    assert (build / f"lib{g.package.name}.a").is_file()


@pytest.mark.parametrize("robot", ROBOTS)
def test_manifest_lists_every_function_with_its_operation_count(generator, robot):
    g = generator.example(robot)
    manifest = json.loads((g.folder / f"{g.package.name}.json").read_text())
    assert list(manifest["functions"]) == sorted(f.key for f in FUNCTIONS if not f.needs_contacts)
    for key, entry in manifest["functions"].items():
        assert entry["symbol"] == f"{g.package.name}_{key}"
        assert entry["ops"] > 0
    assert manifest["joints"] == list(g.robot.chain.joints)
    assert manifest["nq"] == manifest["nv"] == len(manifest["joints"])
    assert set(manifest["versions"]) == {"osc-codegen", "casadi", "pinocchio"}
    assert len(manifest["urdf"]["sha256"]) == 64


EXTRA_STRICT = ("-Wconversion", "-Wdouble-promotion", "-Wshadow")


@pytest.mark.parametrize("compiler", COMPILERS)
@pytest.mark.parametrize("robot", C_ROBOTS)
def test_compiles_cleanly_under_conversion_and_shadow_warnings(generator, robot, compiler, tmp_path):
    g = generator.example(robot)
    subprocess.run([compiler, *STRICT_FLAGS, *EXTRA_STRICT, "-O1", "-c", str(g.folder / f"{g.package.name}.c"),
                    "-o", str(tmp_path / "x.o")], check=True, capture_output=True, text=True)


@pytest.mark.parametrize("robot", C_ROBOTS)
def test_harness_is_clean_under_address_and_undefined_behaviour_sanitizers(generator, robot, tmp_path):
    from harness import harness_input, harness_source, parse_harness_output

    g = generator.example(robot)
    manifest = g.package.manifest
    (tmp_path / "harness.c").write_text(harness_source(manifest))
    exe = tmp_path / "harness"
    subprocess.run(["gcc", "-std=c99", "-g", "-O1", "-fsanitize=address,undefined", "-fno-sanitize-recover=all",
                    "-fno-omit-frame-pointer", "-I", str(g.folder), str(tmp_path / "harness.c"),
                    str(g.folder / f"{g.package.name}.c"), "-o", str(exe), "-lm"],
                   check=True, capture_output=True, text=True)
    rng = np.random.default_rng(13)
    n = g.library.nq
    shapes = {a["name"]: a["shape"] for entry in manifest["functions"].values() for a in entry["arguments"]
              if a["direction"] == "in" and a["name"] not in ("q", "damping")}
    calls = [{"q": g.reference.random_configuration(rng), "damping": 1e-3,
              **{name: rng.normal(size=shape) for name, shape in shapes.items()}} for _ in range(20)]
    ones = {name: np.ones(shape) for name, shape in shapes.items()}
    calls.append({"q": np.zeros(n), "damping": 1e-3, **ones})  # UR5: singular
    calls.append({"q": np.full(n, np.nan), "damping": -1.0, **ones})
    run = subprocess.run([str(exe)], input=harness_input(manifest, calls), capture_output=True, text=True,
                         env={"ASAN_OPTIONS": "detect_leaks=1:abort_on_error=0", "UBSAN_OPTIONS": "print_stacktrace=1"})
    assert run.returncode == 0 and "runtime error" not in run.stderr and "Sanitizer" not in run.stderr, run.stderr
    for values, printed in zip(calls, parse_harness_output(manifest, run.stdout, len(calls))):
        for key, (rc, outputs) in printed.items():
            args = [values[a["name"]] for a in manifest["functions"][key]["arguments"] if a["direction"] == "in"]
            rc_ref, expected = g.library.call(key, *args)
            assert rc == rc_ref, key
            for out, ref in zip(outputs, expected):
                np.testing.assert_allclose(out, ref, rtol=1e-9, atol=1e-9 * max(1.0, np.nanmax(np.abs(ref), initial=0)))


@pytest.mark.parametrize("robot", C_ROBOTS)
def test_stack_use_is_static_and_small(generator, robot, tmp_path):
    from osc_codegen.verify import stack_usage

    g = generator.example(robot)
    usage = stack_usage(g.folder, g.package.manifest, tmp_path)  # raises on a dynamic frame
    assert set(usage) == set(g.package.manifest["functions"])
    # the README's table: about 2 KiB at most in one block; cut into stages, the values carried
    # between them sit in a work array on the stack too (Panda cut at 1000 operations: 10 KiB),
    # as do the compact form's calls' arguments and results (Baxter: 11 KiB)
    assert max(usage.values()) <= (16 if robot in (STAGED, COMPACT) else 8) * 1024, usage


#: What the generated C may import from the C library (README.md, "Why"): per folder kind.
_IMPORTS = {"scalar": {"sin", "cos", "sincos", "sqrt", "fabs", "sinf", "cosf", "sincosf", "sqrtf", "fabsf"},
            "batch": {"memcpy"}}


@pytest.mark.parametrize("folder,optimisation", [("panda", "-O0"), ("panda", "-O2"), ("kinova", "-O2"),
                                                 ("panda_batch", "-O2")])
def test_the_c_imports_only_what_the_readme_says(tmp_path, folder, optimisation):
    source = next((REPO / "generated" / folder).glob("*.c"))
    obj = tmp_path / "robot.o"
    subprocess.run(["gcc", "-std=c99", optimisation, "-c", str(source), "-o", str(obj)], check=True)
    imported = set(subprocess.run(["nm", "-u", str(obj)], check=True, capture_output=True, text=True).stdout.split())
    imported -= {"U"}
    allowed = _IMPORTS["scalar"] | (_IMPORTS["batch"] if folder.endswith("_batch") else set())
    vector_maths = {s for s in imported if s.startswith("_ZGV") and s.endswith(("_sin", "_cos", "_sinf", "_cosf"))}
    assert imported - vector_maths <= allowed, imported - allowed
    assert folder.endswith("_batch") or not vector_maths
