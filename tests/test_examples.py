"""examples/: the controller skeleton and the CI drift check, against the committed panda folder."""

from __future__ import annotations

import os
import subprocess

import pytest

from osc_codegen.examples import EXAMPLES, example_urdf
from osc_codegen.runtime import STRICT_FLAGS

from helpers import REPO

PANDA_DIR = REPO / "generated" / "panda"
PANDA_OPTIONS = ["--tip", "panda_hand_tcp", "--lock", "panda_finger_joint1", "panda_finger_joint2"]


@pytest.mark.parametrize("compiler", ["gcc", "clang"])
def test_controller_example_compiles_strictly_and_runs(compiler, tmp_path):
    exe = tmp_path / "controller"
    subprocess.run([compiler, *STRICT_FLAGS, "-O2", "-I", str(PANDA_DIR), str(REPO / "examples" / "controller.c"),
                    str(PANDA_DIR / "panda.c"), "-o", str(exe), "-lm"], check=True, capture_output=True, text=True)
    run = subprocess.run([str(exe), "20"], capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, run.stderr
    assert "20 cycles, 0 damped" in run.stdout
    assert len([line for line in run.stdout.splitlines() if line.startswith("tau[")]) == 7


def test_controller_example_builds_through_add_subdirectory(tmp_path):
    build = tmp_path / "build"
    subprocess.run(["cmake", "-S", str(REPO / "examples"), "-B", str(build), f"-DOSC_ROBOT_DIR={PANDA_DIR}",
                    "-DCMAKE_C_FLAGS=-Wall -Wextra -Werror -pedantic"], check=True, capture_output=True, text=True)
    subprocess.run(["cmake", "--build", str(build)], check=True, capture_output=True, text=True)
    run = subprocess.run([str(build / "controller"), "5"], capture_output=True, text=True, timeout=60)
    assert run.returncode == 0 and "5 cycles" in run.stdout


def _check_robot(urdf, folder):
    env = {**os.environ, "OSC_VERIFY_SAMPLES": "30"}
    return subprocess.run(["sh", str(REPO / "examples" / "ci" / "check-robot.sh"), str(urdf), str(folder),
                           *PANDA_OPTIONS], capture_output=True, text=True, env=env, timeout=600)


def test_ci_check_passes_on_the_committed_folder():
    run = _check_robot(example_urdf(EXAMPLES["panda"].urdf), PANDA_DIR)
    assert run.returncode == 0, run.stdout + run.stderr
    assert "up to date" in run.stdout and "all 14 functions within" in run.stdout


def test_ci_check_fails_when_the_robot_description_drifts(tmp_path):
    urdf = tmp_path / "panda.urdf"
    urdf.write_text(example_urdf(EXAMPLES["panda"].urdf).read_text().replace('<mass value="', '<mass value="1', 1))
    run = _check_robot(urdf, PANDA_DIR)
    assert run.returncode == 1
    assert "differs from what the generator makes now" in run.stderr
