"""Where Ω is singular the factoring functions say so: return 1, every output NaN."""

from __future__ import annotations

import numpy as np
import pytest

# UR5 stretched out (elbow 0) with the wrist aligned (wrist_2 0): Ω loses rank.
UR5_SINGULAR = np.zeros(6)


@pytest.mark.parametrize("key,inputs", [
    ("lambda", (UR5_SINGULAR,)),
    ("coriolis", (UR5_SINGULAR, np.ones(6))),
    ("gravity", (UR5_SINGULAR,)),
    ("dynamics", (UR5_SINGULAR, np.ones(6))),
])
def test_singular_pose_returns_one_and_nan(generator, key, inputs):
    rc, outputs = generator.example("ur5").library.call(key, *inputs)
    assert rc == 1
    for out in outputs:
        assert np.all(np.isnan(out))


def test_jtf_is_exact_at_a_singular_pose(generator):
    g = generator.example("ur5")
    f = np.arange(1.0, 7.0)
    rc, (tau,) = g.library.call("jtf", UR5_SINGULAR, f)
    assert rc == 0
    np.testing.assert_allclose(tau, g.reference.jacobian(UR5_SINGULAR).T @ f, rtol=1e-12, atol=1e-12)


def test_elbow_approaching_singularity_fails_only_at_the_threshold(generator):
    g = generator.example("ur5")
    q = np.array([0.3, -1.0, 0.0, -0.8, 1.2, 0.4])
    codes = []
    for elbow in (1e-1, 1e-2, 1e-3, 0.0):
        q[2] = elbow
        rc, (lam,) = g.library.call("lambda", q)
        codes.append(rc)
        if rc == 0:
            assert np.all(np.isfinite(lam))
    assert codes[:3] == [0, 0, 0] and codes[3] == 1


def test_non_finite_configuration_returns_one(generator):
    q = np.array([0.1, np.nan, 0.2, 0.3, 0.4, 0.5])
    rc, (lam,) = generator.example("ur5").library.call("lambda", q)
    assert rc == 1 and np.all(np.isnan(lam))
