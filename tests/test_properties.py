"""Identities that need no reference, on seeded random chains and configurations."""

from __future__ import annotations

import numpy as np
import pytest

from osc_codegen.model import RobotSpec

from urdfs import random_chain

CHAINS = [(6, 31), (8, 33)]


@pytest.fixture(scope="module")
def chains(generator, tmp_path_factory):
    folder = tmp_path_factory.mktemp("chains")
    built = {}
    for n, seed in CHAINS:
        urdf = folder / f"chain{n}.urdf"
        urdf.write_text(random_chain(n, seed=seed, name=f"chain{n}"))
        for frame in ("world", "local"):
            built[(n, frame)] = generator.spec(RobotSpec(urdf, "tip"), frame, f"chain{n}_{frame}").library
    urdf = folder / f"chain{CHAINS[0][0]}.urdf"
    zero_g = RobotSpec(urdf, "tip", gravity=(0.0, 0.0, 0.0))
    built["zero_gravity"] = generator.spec(zero_g, "world", "chain_zero_g").library
    return built


def _poses(lib, seed, count=40):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        yield rng.uniform(-2.5, 2.5, lib.nq), rng.normal(size=lib.nv) * 2.0


def _conditioned(lib, q, cond_max=1e6):
    rc, (omega,) = lib.call("omega", q)
    return rc == 0 and np.linalg.cond(omega) <= cond_max, omega


@pytest.mark.parametrize("frame", ["world", "local"])
@pytest.mark.parametrize("n", [n for n, _ in CHAINS])
def test_lambda_is_symmetric_positive_definite_and_inverts_omega(chains, n, frame):
    lib = chains[(n, frame)]
    checked = 0
    for q, _ in _poses(lib, n):
        ok, omega = _conditioned(lib, q)
        if not ok:
            continue
        rc, (lam,) = lib.call("lambda", q)
        assert rc == 0
        np.testing.assert_allclose(lam, lam.T, rtol=0, atol=1e-12 * np.abs(lam).max())
        assert np.linalg.eigvalsh(lam).min() > 0
        assert np.linalg.norm(lam @ omega - np.eye(6)) <= 1e-9
        checked += 1
    assert checked >= 20


@pytest.mark.parametrize("n", [n for n, _ in CHAINS])
def test_dynamics_equals_the_separate_functions(chains, n):
    lib = chains[(n, "world")]
    for q, qd in _poses(lib, 100 + n, 20):
        rc, (lam, mu, p) = lib.call("dynamics", q, qd)
        parts = [lib.call("lambda", q), lib.call("coriolis", q, qd), lib.call("gravity", q)]
        assert [r for r, _ in parts] == [rc, rc, rc]
        if rc == 0:
            for together, (_, (alone,)) in zip((lam, mu, p), parts):
                np.testing.assert_allclose(together, alone, rtol=1e-12, atol=1e-12 * np.abs(alone).max())


@pytest.mark.parametrize("n", [n for n, _ in CHAINS])
def test_coriolis_is_zero_at_rest_and_quadratic_in_velocity(chains, n):
    lib = chains[(n, "world")]
    for q, qd in _poses(lib, 200 + n, 20):
        if not _conditioned(lib, q)[0]:
            continue
        rc, (mu0,) = lib.call("coriolis", q, np.zeros(lib.nv))
        assert rc == 0 and np.all(np.abs(mu0) <= 1e-12)
        _, (mu1,) = lib.call("coriolis", q, qd)
        _, (mu3,) = lib.call("coriolis", q, 3.0 * qd)
        np.testing.assert_allclose(mu3, 9.0 * mu1, rtol=1e-8, atol=1e-9 * np.abs(mu3).max())


def test_gravity_force_vanishes_without_gravity(chains):
    lib = chains["zero_gravity"]
    for q, _ in _poses(lib, 300, 20):
        rc, (p,) = lib.call("gravity", q)
        assert rc != 0 or np.all(p == 0.0)


@pytest.mark.parametrize("frame", ["world", "local"])
@pytest.mark.parametrize("n", [n for n, _ in CHAINS])
def test_jtf_is_linear_and_its_transpose_gives_omega(chains, n, frame):
    """τ is linear in F, and Jᵀ (its columns: τ for the unit forces) has full rank
    wherever Ω = J M⁻¹ Jᵀ is well conditioned."""
    lib = chains[(n, frame)]
    rng = np.random.default_rng(400 + n)
    for q, _ in _poses(lib, 400 + n, 10):
        JT = np.column_stack([lib.call("jtf", q, e)[1][0] for e in np.eye(6)])
        f = rng.normal(size=6)
        rc, (tau,) = lib.call("jtf", q, f)
        assert rc == 0
        np.testing.assert_allclose(tau, JT @ f, rtol=1e-12, atol=1e-12 * np.abs(tau).max())
        ok, omega = _conditioned(lib, q)
        if ok:  # Ω is positive definite exactly where J has full row rank
            assert np.linalg.matrix_rank(JT, tol=1e-10 * np.abs(JT).max()) == 6


@pytest.mark.parametrize("n", [n for n, _ in CHAINS])
def test_damped_lambda_tends_to_lambda_as_damping_vanishes(chains, n):
    lib = chains[(n, "world")]
    for q, _ in _poses(lib, 500 + n, 10):
        if not _conditioned(lib, q, 1e4)[0]:
            continue
        _, (lam,) = lib.call("lambda", q)
        errors = [np.linalg.norm(lib.call("lambda_damped", q, d)[1][0] - lam) / np.linalg.norm(lam)
                  for d in (1e-2, 1e-4, 1e-6)]
        assert errors[0] > errors[1] > errors[2] and errors[2] < 1e-2
