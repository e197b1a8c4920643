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


@pytest.mark.parametrize("joint,start", [(2, 1e-2), (4, 1e-2)])  # elbow, then wrist_2
def test_sweep_into_singularity_fails_undamped_and_stays_bounded_damped(generator, joint, start):
    g = generator.example("ur5")
    q = np.array([0.3, -1.0, 0.9, -0.8, 1.2, 0.4])
    damping = 1e-3
    undamped_codes = []
    for value in np.concatenate([np.geomspace(start, 1e-9, 15), [0.0]]):
        q[joint] = value
        rc, outputs = g.library.call("dynamics", q, np.ones(6))
        undamped_codes.append(rc)
        rc_d, (lam_d, mu_d, p_d) = g.library.call("dynamics_damped", q, np.ones(6), damping)
        assert rc_d == 0
        assert all(np.all(np.isfinite(x)) for x in (lam_d, mu_d, p_d))
        # (Ω + d·1)⁻¹ has no eigenvalue above 1/d.
        assert np.linalg.eigvalsh(lam_d).max() <= 1.0 / damping * (1 + 1e-9)
        rc_l, (lam_l,) = g.library.call("lambda_damped", q, damping)
        assert rc_l == 0 and np.allclose(lam_l, lam_d, rtol=1e-12, atol=0)
    assert undamped_codes[0] == 0 and undamped_codes[-1] == 1
    # Once the factor fails it keeps failing closer in: the threshold is monotone along the sweep.
    first = undamped_codes.index(1)
    assert all(code == 1 for code in undamped_codes[first:])


@pytest.mark.parametrize("damping", [0.0, -1.0, float("nan"), float("inf")])
def test_damped_functions_refuse_a_damping_that_is_not_positive_and_finite(generator, damping):
    rc, (lam,) = generator.example("ur5").library.call("lambda_damped", np.full(6, 0.3), damping)
    assert rc == 1 and np.all(np.isnan(lam))


def test_omega_is_defined_at_a_singular_pose(generator):
    g = generator.example("ur5")
    rc, (omega,) = g.library.call("omega", UR5_SINGULAR)
    assert rc == 0
    np.testing.assert_allclose(omega, g.reference.values(UR5_SINGULAR, np.zeros(6)).omega, rtol=1e-12, atol=1e-13)
    assert np.linalg.eigvalsh(omega).min() < 1e-12 * np.linalg.eigvalsh(omega).max()
