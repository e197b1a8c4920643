"""Ill-conditioned robots: masses and inertias over many orders of magnitude (tests/urdfs.py,
ILL_CONDITIONED), checked against a 40-digit solve of Pinocchio's own M, J, h, g and J̇ q̇
(reference.PreciseValues), which says which of two double-precision answers is right; and
generation's own check, which refuses to write functions that lose digits."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from osc_codegen import frames
from osc_codegen.catalog import GenerationOptions, parse_task
from osc_codegen.cli import main
from osc_codegen.functions import build_functions
from osc_codegen.model import RobotSpec, load_robot
from osc_codegen.reference import Reference
from osc_codegen.verify import TracedFunctions, compare_with_reference

from helpers import TOLERANCE
from urdfs import ILL_CONDITIONED, ill_conditioned


@pytest.fixture(scope="module")
def files(tmp_path_factory) -> dict[str, tuple[Path, str]]:
    """Each ill-conditioned robot's URDF file and task."""
    folder = tmp_path_factory.mktemp("ill_conditioned")
    out = {}
    for name in ILL_CONDITIONED:
        text, task = ill_conditioned(name)
        (folder / f"{name}.urdf").write_text(text)
        out[name] = (folder / f"{name}.urdf", task)
    return out


def _traced_against(path: Path, task: str, precise: bool, samples: int = 20, **options):
    robot = load_robot(RobotSpec(urdf=path, tip="tip"))
    opts = GenerationOptions(task=parse_task(task), **options)
    traced = TracedFunctions(build_functions(robot.chain, opts, "x"), robot.chain.nv, opts.task_dim)
    return compare_with_reference(traced, Reference.of(robot, opts, precise=precise), samples, seed=5)


@pytest.mark.parametrize("name", ILL_CONDITIONED)
@pytest.mark.parametrize("frame", ["world", pytest.param("local", marks=pytest.mark.full)])
def test_ill_conditioned_robots_match_the_high_precision_reference(files, name, frame):
    result = _traced_against(*files[name], precise=True, frame=frame)
    assert result.samples - result.ill_conditioned >= 15 and len(result.max_error) == len(GenerationOptions().specs())
    assert max(result.max_error.values()) <= TOLERANCE, result.max_error


def test_the_compiled_ginger_like_robot_matches_the_high_precision_reference(generator, files):
    path, task = files["ginger_like"]
    g = generator.spec(RobotSpec(urdf=path, tip="tip"), "world", "ginger_like", parse_task(task))
    result = compare_with_reference(g.library, Reference.of(g.robot, GenerationOptions(task=parse_task(task)),
                                                            precise=True), 30, seed=3)
    assert not result.failed_calls and max(result.max_error.values()) <= TOLERANCE, result.max_error


def test_the_high_precision_reference_tells_the_better_double_route(files):
    # Point masses only: Pinocchio's route (CRBA, an LU solve, a pseudo-inverse) is the less
    # accurate of the two double answers here; the 40-digit solve says so.
    path, task = files["point_masses"]
    against_precise = _traced_against(path, task, precise=True)
    against_pinocchio = _traced_against(path, task, precise=False)
    assert max(against_precise.max_error.values()) < 1e-12
    assert max(against_pinocchio.max_error.values()) > 10 * max(against_precise.max_error.values())


def test_a_far_common_normal_is_not_used_by_the_dh_frames(files, monkeypatch):
    chain = load_robot(RobotSpec(urdf=files["ginger_like"][0], tip="tip")).chain
    slides = [abs(link.slide) for link in frames.reframe(chain).links]
    assert max(slides) < 1.0
    monkeypatch.setattr(frames, "FAR_FOOT", float("inf"))  # the frames as they were laid out before
    assert max(abs(link.slide) for link in frames.reframe(chain).links) > 800.0


def _generate(files, tmp_path, *more: str) -> tuple[int, Path]:
    path, task = files["ginger_like"]
    out = tmp_path / "out"
    return main([str(path), "--tip", "tip", "--task", task, "--out", str(out), "--quiet", *more]), out


def test_generation_refuses_functions_that_lose_digits(files, tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(frames, "FAR_FOOT", float("inf"))  # DH-like frames 836 m from the wrist's mass
    code, out = _generate(files, tmp_path)
    err = capsys.readouterr().err
    assert code == 1 and not out.exists()
    assert "lambda (" in err and "nothing written" in err and "--allow-inaccurate" in err, err


def test_allow_inaccurate_writes_the_folder_with_a_warning_and_the_errors(files, tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(frames, "FAR_FOOT", float("inf"))
    code, out = _generate(files, tmp_path, "--allow-inaccurate")
    assert code == 0 and "written anyway" in capsys.readouterr().err
    manifest = json.loads((out / "ginger_like.json").read_text())
    assert manifest["generation_check"]["within_tolerance"] is False
    assert manifest["functions"]["lambda"]["error_at_generation"] > TOLERANCE


def test_the_manifest_records_the_error_measured_at_generation(generator):
    manifest = generator.package("ur5").manifest
    assert manifest["generation_check"]["within_tolerance"] is True
    assert manifest["generation_check"]["reference"].startswith("Pinocchio")
    errors = [entry["error_at_generation"] for entry in manifest["functions"].values()]
    assert all(e is not None and 0.0 <= e <= TOLERANCE for e in errors) and np.max(errors) > 0.0
