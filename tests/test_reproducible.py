"""The same bytes on every x86-64 machine: the golden folders regenerate unchanged where the
processor makes OpenBLAS take another kernel, and their code where glibc's libm takes its
variant without fused multiply-adds (docs/conventions.md, "Reproducible output"). The BLAS
run is ``python tests/update_golden.py --check`` in a subprocess, which is what ``--check``
in a user's CI does; the manifests hold each function's operation count, so the same bytes
are the same counts."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from osc_codegen import arith

from helpers import REPO

_BLAS_PROBE = ("import json, numpy, threadpoolctl; print(json.dumps([i.get('architecture') for i in "
               "threadpoolctl.threadpool_info() if i.get('internal_api') == 'openblas']))")


def _openblas_core(env: dict[str, str]) -> list[str]:
    """The core types of the OpenBLAS libraries numpy loads under ``env`` (threadpoolctl)."""
    pytest.importorskip("threadpoolctl")
    out = subprocess.run([sys.executable, "-c", _BLAS_PROBE], env=env, check=True, capture_output=True, text=True)
    return json.loads(out.stdout)


def _regenerates_unchanged(env: dict[str, str]) -> None:
    run = subprocess.run([sys.executable, str(REPO / "tests" / "update_golden.py"), "--check"], env=env,
                         capture_output=True, text=True, cwd=REPO)
    assert run.returncode == 0, run.stderr[-4000:]


#: OPENBLAS_CORETYPE → the core types OpenBLAS may report for it: numpy's DYNAMIC_ARCH build
#: has no Prescott kernel of its own and runs its oldest, Katmai's, for it.
_REPORTED = {"Prescott": ("Prescott", "Katmai"), "Sandybridge": ("Sandybridge",)}


@pytest.mark.parametrize("core", [
    "Prescott",
    pytest.param("Sandybridge", marks=pytest.mark.full),
])
def test_golden_folders_regenerate_unchanged_under_another_blas_kernel(core):
    here = _openblas_core(dict(os.environ))
    if not here:
        pytest.skip("numpy does not use OpenBLAS here: no kernel to change")
    if set(here) <= set(_REPORTED[core]):
        pytest.skip(f"OpenBLAS runs {here} here already: OPENBLAS_CORETYPE={core} changes nothing")
    env = dict(os.environ, OPENBLAS_CORETYPE=core)
    env.pop("OPENBLAS_L2_SIZE", None)  # set with the core type on some machines
    there = _openblas_core(env)
    assert there and set(there) <= set(_REPORTED[core]), f"OpenBLAS ran {there}, not {core}, under the variable"
    _regenerates_unchanged(env)


#: An argument where glibc's sin with fused multiply-adds and without differ in the last bit.
_SPLIT_SINE = -0.41110625721535854


_REGENERATE = """
import sys
from pathlib import Path
sys.path.insert(0, {tests!r})
from update_golden import golden_commands
from osc_codegen.cli import main
out = Path(sys.argv[1])
for folder, args in golden_commands().items():
    args[args.index("--out") + 1] = str(out / folder)
    assert main(args) == 0, folder
"""


def _without_measurements(text: str) -> dict:
    """A manifest without the errors generation measured (they follow libm's sin and cos)."""
    manifest = json.loads(text)
    for entry in manifest["functions"].values():
        entry.pop("error_at_generation", None)
    return manifest


@pytest.mark.full
def test_golden_code_regenerates_unchanged_with_libm_without_fused_multiply_adds(tmp_path):
    import math

    if math.sin(_SPLIT_SINE) != arith.sin(_SPLIT_SINE):
        pytest.skip("this libm's sin is not the FMA variant: nothing to switch off")
    env = dict(os.environ, GLIBC_TUNABLES="glibc.cpu.hwcaps=-AVX2,-FMA,-AVX")
    probe = subprocess.run([sys.executable, "-c", f"import math; print(repr(math.sin({_SPLIT_SINE!r})))"], env=env,
                           check=True, capture_output=True, text=True).stdout.strip()
    assert float(probe) != arith.sin(_SPLIT_SINE), "glibc ignored the tunable: its sin is still the FMA variant"
    subprocess.run([sys.executable, "-c", _REGENERATE.format(tests=str(REPO / "tests")), str(tmp_path)], env=env,
                   check=True, capture_output=True, text=True)
    for folder in sorted(tmp_path.iterdir()):
        for made in sorted(folder.iterdir()):
            golden = REPO / "generated" / folder.name / made.name
            if made.suffix == ".json":  # the code's description the same; the measured errors may differ
                assert _without_measurements(made.read_text()) == _without_measurements(golden.read_text()), made
            else:
                assert made.read_bytes() == golden.read_bytes(), made


def test_model_trigonometry_is_correctly_rounded():
    import mpmath

    for x in (_SPLIT_SINE, 0.3, 1.5707963267948966, -2.5, 3.14159265359, 1e-9):
        with mpmath.workprec(200):
            assert arith.sin(x) == float(mpmath.sin(mpmath.mpf(x)))
            assert arith.cos(x) == float(mpmath.cos(mpmath.mpf(x)))
            assert arith.atan2(x, 0.7) == float(mpmath.atan2(mpmath.mpf(x), mpmath.mpf(0.7)))
