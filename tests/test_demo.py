"""The closed loop: the generated law, through the binding, tracks a
figure-eight on Pinocchio's forward dynamics within the README's bound, and the
bound is tight enough to catch a law with a term dropped."""

from __future__ import annotations

import numpy as np
import pytest

import osc_codegen
from osc_codegen.cli import main
from osc_codegen.demo import START, DemoSettings, simulate

#: The README's bound for the demo: RMS position error, RMS orientation error.
POSITION_BOUND = 0.12e-3  # m
ORIENTATION_BOUND = 0.05e-3  # rad
SHORT = DemoSettings(duration=2.0)


def _loop(generator, robot, law=None):
    g = generator.example(robot)
    return simulate(osc_codegen.load(g.folder), g.robot.reference, g.reference, np.array(START[robot]), SHORT, law)


def _without_coriolis(robot, q, qd, a_des, tau0):
    return robot.osc(q, qd, a_des, tau0) - robot.jtf(q, robot.coriolis(q, qd))


@pytest.mark.parametrize("robot", ["panda", "ur5"])
def test_demo_tracks_the_figure_eight_within_the_documented_bound(generator, robot):
    result = _loop(generator, robot)
    assert result.rms_position_error <= POSITION_BOUND, result.rms_position_error
    assert result.rms_orientation_error <= ORIENTATION_BOUND, result.rms_orientation_error
    assert np.ptp(result.position[:, 1]) > 0.2  # it did move through the figure


@pytest.mark.parametrize("robot", ["panda", "ur5"])
def test_demo_bound_fails_when_the_coriolis_force_is_dropped(generator, robot):
    result = _loop(generator, robot, _without_coriolis)
    assert result.rms_position_error > POSITION_BOUND or result.rms_orientation_error > ORIENTATION_BOUND


def test_demo_command_prints_the_errors_and_writes_a_png(tmp_path, capsys):
    out = tmp_path / "demo.png"
    assert main(["demo", "ur5", "--duration", "0.2", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "RMS position error" in printed and "RMS orientation error" in printed
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
