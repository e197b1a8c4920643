"""The legged closed loop (examples/legged_loop.py): Go2 in MuJoCo, on a ground plane, under the
generated whole-body law. MuJoCo's model is the one the C was generated from; the trunk tracks
its sway within the bounds measured on it; the feet slip less than 2 mm at their contact points;
the forces, the law's and MuJoCo's, push and stay inside the friction cone. The bounds are tight
enough to catch the trunk's feedforward left out."""

from __future__ import annotations

import numpy as np
import pytest

from helpers import assert_rms_max_within, example_loop, example_mass, example_measurements

#: The trunk's errors after the stand: (RMS, max). Measured over the example's 5 s (height
#: 4.5 and 8.2 um, roll 22 and 45 urad, pitch 27 and 54 urad), with about twice the margin.
HEIGHT_BOUND = (10e-6, 20e-6)  # m
ROLL_BOUND = (50e-6, 100e-6)  # rad
PITCH_BOUND = (60e-6, 120e-6)  # rad
#: The target for each foot's slip at its contact point (measured: 0.03 to 0.12 mm).
SLIP_BOUND = 2e-3  # m


@pytest.fixture(scope="module")
def loop(tmp_path_factory):
    """The example module and Go2's package, generated with only the functions it calls."""
    return example_loop("legged_loop", tmp_path_factory.mktemp("go2") / "go2")


@pytest.fixture(scope="module")
def measured(loop):
    """The example's own run (5 s): the slip creeps with time, so a shorter run would flatter it."""
    return example_measurements(loop)


def test_mujocos_model_is_the_one_the_law_was_generated_from(loop):
    example, robot = loop
    assert example.model_check(robot) < 1e-12


def test_the_trunk_tracks_its_sway_within_the_measured_bounds(measured):
    assert_rms_max_within(measured, {"height": HEIGHT_BOUND, "roll": ROLL_BOUND, "pitch": PITCH_BOUND})


def test_the_feet_stay_down_and_slip_less_than_two_millimetres(measured):
    assert measured["lost_contacts"] == 0
    assert max(measured["slip"]) < SLIP_BOUND, measured["slip"]
    assert max(measured["drift"]) > 1e-3  # the centres rolled: the slip is not the centres' travel


def test_the_forces_push_and_stay_inside_the_friction_cone(measured):
    weight_per_foot = example_mass("go2_description/urdf/go2.urdf") * 9.81 / 4
    for who in ("law", "contact"):
        assert measured[f"{who}_normal_min"] > 0.5 * weight_per_foot, (who, measured[f"{who}_normal_min"])
        assert measured[f"{who}_ratio_max"] < 1.0, (who, measured[f"{who}_ratio_max"])  # MuJoCo's friction 1


def test_the_bounds_fail_without_the_trunks_feedforward(loop):
    example, robot = loop
    result = example.simulate(robot, example.LoopSettings(duration=1.5, feedforward=False))
    r = result.measurements()
    assert r["height_rms"] > HEIGHT_BOUND[0] and r["roll_rms"] > ROLL_BOUND[0] and r["pitch_rms"] > PITCH_BOUND[0]
    assert np.ptp(result.height[:, 1]) > 0.02  # the reference did sway
