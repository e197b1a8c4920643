"""``--payload``: the tip body's extra inertia as a runtime input of every function."""

from __future__ import annotations

import numpy as np
import pytest

from osc_codegen.examples import EXAMPLES
from osc_codegen.verify import compare_with_reference

from helpers import FRAMES, ROBOTS, TOLERANCE


def _with_payload(generator, robot, frame="world"):
    return generator.spec(EXAMPLES[robot].spec(), frame, f"{robot}_{frame}_payload", payload=True)


@pytest.mark.parametrize("frame", FRAMES)
@pytest.mark.parametrize("robot", ROBOTS)
def test_payload_functions_match_pinocchio_with_the_payload_on_the_tip_body(generator, robot, frame):
    g = _with_payload(generator, robot, frame)
    result = compare_with_reference(g.library, g.reference, 300, seed=41)
    assert result.samples - result.ill_conditioned >= 240
    assert not result.failed_calls
    assert set(result.max_error) == set(g.package.manifest["functions"])
    assert max(result.max_error.values()) <= TOLERANCE, result.max_error


@pytest.mark.parametrize("robot", ROBOTS)
def test_every_function_takes_the_payload_right_after_q(generator, robot):
    manifest = _with_payload(generator, robot).package.manifest
    assert manifest["payload"] == ["m", "cx", "cy", "cz", "Ixx", "Ixy", "Ixz", "Iyy", "Iyz", "Izz"]
    for key, entry in manifest["functions"].items():
        names = [a["name"] for a in entry["arguments"]]
        assert names[:2] == ["q", "payload"], key
        assert entry["arguments"][1]["shape"] == [10]


@pytest.mark.parametrize("robot", ROBOTS)
def test_zero_payload_gives_the_numbers_of_the_build_without_it(generator, robot):
    g, plain = _with_payload(generator, robot), generator.example(robot)
    rng = np.random.default_rng(42)
    zero = np.zeros(10)
    for _ in range(30):
        values = {"q": plain.reference.random_configuration(rng), "qd": rng.normal(size=plain.library.nv),
                  "f": rng.normal(size=6), "a_des": rng.normal(size=6), "tau0": rng.normal(size=plain.library.nv),
                  "damping": 1e-3}
        for key, entry in plain.package.manifest["functions"].items():
            args = [values[a["name"]] for a in entry["arguments"] if a["direction"] == "in"]
            rc, expected = plain.library.call(key, *args)
            rc_p, got = g.library.call(key, args[0], zero, *args[1:])
            assert rc_p == rc, key
            for a, b in zip(got, expected):
                np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12 * max(1.0, np.nanmax(np.abs(b))))


def test_payload_changes_lambda_by_the_carried_mass(generator):
    g = _with_payload(generator, "panda")
    q = g.reference.random_configuration(np.random.default_rng(43))
    payload = np.zeros(10)
    _, (empty,) = g.library.call("lambda", q, payload)
    payload[0] = 2.0  # a point mass at the tip point
    _, (loaded,) = g.library.call("lambda", q, payload)
    np.testing.assert_allclose((loaded - empty)[:3, :3], 2.0 * np.eye(3), atol=1e-9)
