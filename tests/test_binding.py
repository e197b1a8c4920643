"""``osc_codegen.load(DIR)``: the generated folder from Python."""

from __future__ import annotations

import shutil

import numpy as np
import pytest

import osc_codegen
from osc_codegen.errors import OscError


def test_load_builds_into_the_cache_once_and_never_into_the_folder(generator, binding_cache, tmp_path):
    folder = tmp_path / "ur5"
    shutil.copytree(generator.example("ur5").folder, folder)
    before = sorted(p.name for p in folder.iterdir())
    osc_codegen.load(folder)
    built = sorted(binding_cache.glob("libur5-*.so"))
    assert len(built) >= 1
    stamp = {p: p.stat().st_mtime_ns for p in built}
    osc_codegen.load(folder)
    assert {p: p.stat().st_mtime_ns for p in sorted(binding_cache.glob("libur5-*.so"))} == stamp
    assert sorted(p.name for p in folder.iterdir()) == before


def test_an_edited_folder_is_rebuilt(generator, binding_cache, tmp_path):
    folder = tmp_path / "ur5"
    shutil.copytree(generator.example("ur5").folder, folder)
    osc_codegen.load(folder)
    count = len(list(binding_cache.glob("libur5-*.so")))
    source = folder / "ur5.c"
    source.write_text(source.read_text() + "\n/* edited */\n")
    osc_codegen.load(folder)
    assert len(list(binding_cache.glob("libur5-*.so"))) == count + 1


def test_a_native_build_is_cached_apart_per_processor(generator, binding_cache, monkeypatch):
    """``load(DIR, native=True)`` builds with NATIVE_FLAGS; its cache key holds the flags and,
    for -march=native, the processor (a cache shared between machines). Nothing is compiled:
    the compile routine is replaced by one that records its flags."""
    from osc_codegen import binding, runtime

    folder, manifest = generator.example("ur5").folder, generator.example("ur5").library.manifest
    compiled = []

    def record(folder, name, library, compiler="cc", flags=()):
        compiled.append(flags)
        library.parent.mkdir(parents=True, exist_ok=True)
        library.write_bytes(b"")
        return library

    monkeypatch.setattr(runtime, "compile_shared", record)
    default = runtime.build_library(folder, manifest, "gcc", runtime.BUILD_FLAGS)
    native = runtime.build_library(folder, manifest, "gcc", runtime.NATIVE_FLAGS)
    monkeypatch.setattr(runtime, "_host_identity", lambda: "another processor")
    elsewhere = runtime.build_library(folder, manifest, "gcc", runtime.NATIVE_FLAGS)
    assert len({default, native, elsewhere}) == 3 and compiled[1] == runtime.NATIVE_FLAGS
    assert "-march=native" in runtime.NATIVE_FLAGS and "-O3" in runtime.NATIVE_FLAGS
    seen = []
    monkeypatch.setattr(binding, "build_library", lambda f, m, c, flags: seen.append(flags) or default)
    monkeypatch.setattr(binding, "GeneratedLibrary", lambda library, m: generator.example("ur5").library)
    osc_codegen.load(folder, native=True)
    osc_codegen.load(folder)
    assert seen == [runtime.NATIVE_FLAGS, runtime.BUILD_FLAGS]


@pytest.mark.parametrize("robot", ["panda", "ur5"])
def test_binding_methods_return_the_generated_numbers_in_their_shapes(generator, robot):
    g = generator.example(robot)
    r = osc_codegen.load(g.folder)
    n, m = g.library.nv, g.library.task_dim
    assert (r.nq, r.nv, r.task_dim, r.joints) == (g.library.nq, n, m, g.robot.chain.joints)
    rng = np.random.default_rng(31)
    q, qd = g.reference.random_configuration(rng), rng.normal(size=n)
    f, a, tau0 = rng.normal(size=m), rng.normal(size=m), rng.normal(size=n)
    ref = g.reference.values(q, qd)
    lam, mu, p = r.dynamics(q, qd)
    assert lam.shape == (m, m) and mu.shape == (m,) and p.shape == (m,)
    np.testing.assert_allclose(r.lambda_(q), ref.lambda_, rtol=1e-9, atol=1e-9 * np.abs(ref.lambda_).max())
    np.testing.assert_allclose(r.coriolis(q, qd), mu, rtol=1e-12)
    np.testing.assert_allclose(r.gravity(q), p, rtol=1e-12)
    np.testing.assert_allclose(r.jtf(q, f), ref.jacobian.T @ f, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(r.osc(q, qd, a, tau0), ref.osc(a, tau0), rtol=1e-8, atol=1e-8)
    pos, rot = r.pose(q)
    np.testing.assert_allclose(pos, ref.position, atol=1e-12)
    np.testing.assert_allclose(rot, ref.rotation, atol=1e-12)
    assert r.jacobian(q).shape == (m, n)
    np.testing.assert_allclose(r.jacobian(q), ref.jacobian, atol=1e-12)
    np.testing.assert_allclose(r.bias_acceleration(q, qd), ref.bias_acceleration, atol=1e-12)
    np.testing.assert_allclose(r.joint_gravity(q), ref.joint_gravity, atol=1e-10)


def test_binding_refuses_an_input_of_the_wrong_shape(generator):
    r = osc_codegen.load(generator.example("panda").folder)
    with pytest.raises(ValueError, match=r"q must have shape \(7,\), got \(6,\)"):
        r.lambda_(np.zeros(6))
    with pytest.raises(ValueError, match="qd must have shape"):
        r.coriolis(np.zeros(7), np.zeros((7, 1)))
    with pytest.raises(ValueError, match="damping is a number"):
        r.lambda_damped(np.zeros(7), np.ones(2))


def test_binding_raises_on_a_singular_pose_and_names_the_damped_twin(generator):
    r = osc_codegen.load(generator.example("ur5").folder)
    with pytest.raises(OscError, match="ur5_lambda returned 1: .*singular pose.*lambda_damped"):
        r.lambda_(np.zeros(6))
    assert np.all(np.isfinite(r.lambda_damped(np.zeros(6), 1e-3)))


def test_binding_says_a_non_finite_q_is_not_a_singular_pose(generator):
    r = osc_codegen.load(generator.example("ur5").folder)
    with pytest.raises(OscError, match="ur5_lambda returned 1: an input is not finite") as raised:
        r.lambda_(np.full(6, np.nan))
    assert "singular" not in str(raised.value) and "damped" not in str(raised.value)


def test_load_refuses_a_folder_without_a_manifest(tmp_path):
    with pytest.raises(FileNotFoundError, match="expected one osc-codegen manifest"):
        osc_codegen.load(tmp_path)


def test_binding_passes_the_payload_it_holds(generator):
    from osc_codegen.examples import EXAMPLES

    g = generator.spec(EXAMPLES["ur5"].spec(), "world", "ur5_world_payload", payload=True)
    r = osc_codegen.load(g.folder)
    q = np.full(6, 0.4)
    empty = r.lambda_(q)
    r.set_payload([1.5, 0, 0, 0, 0, 0, 0, 0, 0, 0])
    np.testing.assert_allclose(r.lambda_(q)[:3, :3] - empty[:3, :3], 1.5 * np.eye(3), atol=1e-9)
    with pytest.raises(ValueError, match="payload must be 10 finite numbers"):
        r.set_payload([1.0, 2.0])
