"""The humanoid closed loop (examples/humanoid_loop.py): Talos in MuJoCo on two flat feet under the
generated whole-body law. MuJoCo's model is the one the C was generated from; the gripper tracks
its circle and the trunk and pelvis hold within the bounds measured on them; the soles neither
slip (less than 2 mm) nor turn; each foot's centre of pressure, MuJoCo's and the law's, stays
inside the sole; the forces push and stay inside the friction cone. The bounds are tight enough
to catch the circle's feedforward left out.

Slow (Talos' package generated and compiled, then 5 s simulated: about 30 s on two cores), so
under ``-m full``."""

from __future__ import annotations

import numpy as np
import pytest

from helpers import assert_rms_max_within, example_loop, example_mass, example_measurements

pytestmark = pytest.mark.full

#: After the stand: (RMS, max). Measured over the example's 5 s (gripper 11.0 and 13.0 um,
#: trunk orientation 4.0 and 5.6 urad, pelvis 1.6 and 2.0 um), with about twice the margin.
HAND_BOUND = (22e-6, 26e-6)  # m
TORSO_BOUND = (8e-6, 11e-6)  # rad
BASE_BOUND = (3.2e-6, 4e-6)  # m
#: The target for each sole's slip (measured: 0.013 mm, the contacts' tangential give).
SLIP_BOUND = 2e-3  # m
#: Each sole's rotation over the run (measured 0.43 mrad: the soft contact's toe sinks under the
#: centre of pressure, 2.5 cm ahead of the sole frame).
ROTATION_BOUND = 1e-3  # rad
#: The centre of pressure's distance from the sole's edge (measured 57 mm, MuJoCo's and the law's).
COP_MARGIN = 28e-3  # m


@pytest.fixture(scope="module")
def loop(tmp_path_factory):
    """The example module and Talos' package, generated with only the functions it calls."""
    return example_loop("humanoid_loop", tmp_path_factory.mktemp("talos") / "talos")


@pytest.fixture(scope="module")
def measured(loop):
    """The example's own run (5 s)."""
    return example_measurements(loop)


def test_mujocos_model_is_the_one_the_law_was_generated_from(loop):
    example, robot = loop
    assert example.model_check(robot) < 1e-10


def test_the_hand_tracks_its_circle_and_the_trunk_and_pelvis_hold(measured):
    assert_rms_max_within(measured, {"hand": HAND_BOUND, "torso": TORSO_BOUND, "base": BASE_BOUND})


def test_the_soles_stay_down_flat_and_slip_less_than_two_millimetres(measured):
    assert measured["lost_contacts"] == 0
    assert max(measured["slip"]) < SLIP_BOUND, measured["slip"]
    assert max(measured["foot_rotation"]) < ROTATION_BOUND, measured["foot_rotation"]


def test_the_centre_of_pressure_stays_inside_each_sole(measured):
    for who in ("cop", "law_cop"):  # MuJoCo's contacts' and the law's moment over its normal force
        assert measured[f"{who}_margin"] > COP_MARGIN, (who, measured[f"{who}_margin"])


def test_the_forces_push_and_stay_inside_the_friction_cone(measured):
    weight_per_foot = example_mass("talos_data/robots/talos_full_v2.urdf") * 9.81 / 2
    for who in ("law", "contact"):
        assert measured[f"{who}_normal_min"] > 0.8 * weight_per_foot, (who, measured[f"{who}_normal_min"])
        assert measured[f"{who}_ratio_max"] < 1.0, (who, measured[f"{who}_ratio_max"])  # MuJoCo's friction 1


def test_the_bounds_fail_without_the_circles_feedforward(loop):
    example, robot = loop
    result = example.simulate(robot, example.LoopSettings(duration=1.5, feedforward=False))
    assert result.measurements()["hand_rms"] > HAND_BOUND[0]
    assert np.ptp(result.hand[:, 2, 1]) > 0.04  # the reference did turn: down by most of a radius
