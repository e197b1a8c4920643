"""``--real float``: single precision throughout, for microcontrollers.

Its error against Pinocchio grows as cond(Ω)·ε_float: measured at most
cond(Ω)·7e-8 on Panda and UR5 (500 poses). Where Ω is well conditioned and M is not,
M's conditioning takes over: the MJCF walker's μ is 4e-6 off at cond(Ω) = 2.7 and
cond(M) = 820 (its root slides carry the whole mass). The bound checked is
max(cond(Ω), cond(M))·1e-6.
"""

from __future__ import annotations

import functools
import subprocess

import numpy as np
import pytest
from test_c_code import COMPILERS, EXTRA_STRICT

from osc_codegen.examples import EXAMPLES
from osc_codegen.model import load_robot
from osc_codegen.output import write_folder
from osc_codegen.reference import Reference
from osc_codegen.render import generate_package
from osc_codegen.runtime import STRICT_FLAGS, GeneratedLibrary, compile_shared
from osc_codegen.verify import relative_error

from helpers import MJCF_BUILDS, ROBOTS, mjcf_build

FLOAT_MATH = {"sinf", "cosf", "sqrtf", "sincosf"}


@functools.lru_cache(maxsize=None)
def _float_build(robot: str, root: str):
    from pathlib import Path

    if robot in MJCF_BUILDS:  # MuJoCo-style files: a three-joint body, a ball joint
        loaded, options = mjcf_build(robot, real="float")
    else:
        example = EXAMPLES[robot]
        loaded = load_robot(example.spec())
        options = example.options(real="float")  # pivot threshold 1e-6
    package = generate_package(loaded, options, robot)
    folder = Path(root) / f"{robot}_float"
    write_folder(folder, package.files)
    library = GeneratedLibrary(compile_shared(folder, robot, Path(root) / f"lib{robot}_float.so", "gcc"),
                               package.manifest)
    return folder, library, Reference.of(loaded, options)


@pytest.fixture(scope="module")
def float_root(tmp_path_factory):
    return str(tmp_path_factory.mktemp("float"))


@pytest.mark.parametrize("compiler", COMPILERS)
@pytest.mark.parametrize("robot", ROBOTS)
def test_float_build_is_warning_clean_and_calls_only_float_math(float_root, robot, compiler, tmp_path):
    folder, _, _ = _float_build(robot, float_root)
    obj = tmp_path / "f.o"
    subprocess.run([compiler, *STRICT_FLAGS, *EXTRA_STRICT, "-O2", "-c", str(folder / f"{robot}.c"), "-o", str(obj)],
                   check=True, capture_output=True, text=True)
    undefined = {line.split()[-1] for line in
                 subprocess.run(["nm", "-u", str(obj)], capture_output=True, text=True, check=True).stdout.splitlines()}
    assert undefined <= FLOAT_MATH, undefined - FLOAT_MATH
    header = (folder / f"{robot}.h").read_text()
    assert f"int {robot}_lambda(const float *q, float *lambda);" in header and "double" not in header


@pytest.mark.parametrize("robot", [*ROBOTS, "pr2_two_hands", *MJCF_BUILDS])  # several frames, MJCF
def test_float_error_grows_as_cond_times_float_epsilon(float_root, robot):
    _, lib, reference = _float_build(robot, float_root)
    rng = np.random.default_rng(17)
    checked = 0
    for _ in range(300):
        q = reference.random_configuration(rng)
        qd = rng.uniform(-2.0, 2.0, lib.nv)
        ref = reference.values(q, qd)
        cond = np.linalg.cond(ref.omega)
        rc, (lam, mu, p) = lib.call("dynamics", q, qd)
        if cond > 1e6:
            continue
        cond = max(cond, np.linalg.cond(ref.mass_matrix))
        assert rc == 0
        error = max(relative_error(lam, ref.lambda_), relative_error(mu, ref.mu), relative_error(p, ref.p))
        assert error <= 1e-6 * cond, (cond, error)
        checked += 1
    assert checked >= 250
