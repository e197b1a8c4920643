"""The compact form (compact.py, compact_c.py): the rule that picks it, its numbers bitwise the
straight-line form's, against Pinocchio, its kernels, single precision. The C checks of
test_c_code.py and the twins of test_batch.py run on it too (helpers.COMPACT)."""

from __future__ import annotations

import ctypes
import functools
import subprocess

import casadi as ca
import numpy as np
import pytest

from osc_codegen.catalog import COMPACT_OPERATIONS
from osc_codegen.compact_c import kernel_source
from osc_codegen.examples import EXAMPLES
from osc_codegen.functions import build_functions
from osc_codegen.model import load_robot
from osc_codegen.output import write_folder
from osc_codegen.render import generate_package
from osc_codegen.runtime import STRICT_FLAGS, GeneratedLibrary, compile_shared

from helpers import COMPACT, assert_matches_pinocchio

SEVERAL = "baxter_two_hands"


def _inputs(library: GeneratedLibrary, key: str, reference, rng) -> list:
    """Random inputs for one call of ``key`` (q a random configuration, unit quaternions)."""
    values = []
    for a in library.manifest["functions"][key]["arguments"]:
        if a["direction"] != "in":
            continue
        if a["name"] == "q":
            values.append(reference.random_configuration(rng))
        elif a["name"] == "damping":
            values.append(1e-3)
        else:
            values.append(rng.normal(size=a["shape"]))
    return values


@functools.lru_cache(maxsize=None)
def _built(robot: str, **options):
    example = EXAMPLES[robot]
    loaded = load_robot(example.spec())
    opts = example.options(**options)
    return loaded, opts, build_functions(loaded.chain, opts, "x")


@pytest.mark.parametrize("robot", [SEVERAL, "b1_z1_feet_arm"])
def test_the_rule_picks_the_compact_form_above_the_operation_count(robot):
    """b1-z1's `omega` (7,435 operations) stays straight-line, its `lambda` (13,284) does not."""
    subset = ("omega", "lambda")
    _, _, straight = _built(robot, form="straight", functions=subset)
    _, _, auto = _built(robot, functions=subset)
    assert [b.spec.key for b in auto] == [b.spec.key for b in straight]
    for s, a in zip(straight, auto):
        assert (a.compact is not None) == (s.ops > COMPACT_OPERATIONS), (s.spec.key, s.ops)
        if a.compact is None:
            assert a.ops == s.ops
    assert any(a.compact is not None for a in auto) == (robot != SEVERAL)


def test_the_form_option_forces_either_form():
    _, _, compact = _built(SEVERAL, form="compact", functions=("omega", "lambda", "dynamics", "pose"))
    assert [b.compact is not None for b in compact] == [True, True, True, False]  # pose calls no kernel
    _, _, straight = _built("b1_z1_feet_arm", form="straight", functions=("lambda",))
    assert straight[0].compact is None and straight[0].ops > COMPACT_OPERATIONS


def test_compact_operations_are_the_straight_lines_to_ten_percent():
    """Every kernel folds the constants of its arguments as the straight-line trace does, so a
    call costs what the same step inline costs but for what CasADi simplifies as it builds
    where a call's result meets the next step: a negation folded into a sum (``x + (−y)`` is
    ``x − y``), a product the CSE shares between two steps (docs/generated-c.md)."""
    _, _, straight = _built(SEVERAL, form="straight")
    _, _, compact = _built(SEVERAL, form="compact")
    for s, c in zip(straight, compact):
        assert s.ops <= c.ops <= s.ops * 1.10, (s.spec.key, s.ops, c.ops)  # Baxter forced compact: 8% at most


def _assert_same_numbers(straight: GeneratedLibrary, compact: GeneratedLibrary, reference, keys, samples: int,
                         seed: int, eps: float = float(np.finfo(np.float64).eps)) -> None:
    """Bitwise the same outputs, but where CasADi simplified the straight-line expressions
    across what is a call in the compact form (``(x + y) − y`` is ``x``): there within
    10·ε·cond(Ω) relative. Most outputs must be bitwise equal."""
    rng = np.random.default_rng(seed)
    same = total = 0
    for key in keys:
        for _ in range(samples):
            inputs = _inputs(compact, key, reference, rng)
            rc_s, out_s = straight.call(key, *inputs)
            rc_c, out_c = compact.call(key, *inputs)
            assert rc_s == rc_c, key
            if rc_s != 0:
                continue
            omega = np.asarray(straight.call("omega", inputs[0])[1][0], dtype=np.float64)
            bound = 10 * eps * np.linalg.cond(omega)
            for a, b in zip(out_s, out_c):
                a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
                total += 1
                same += np.array_equal(a, b)
                assert np.linalg.norm(a - b) <= bound * max(np.linalg.norm(a), 1e-300), (key, np.linalg.norm(a - b))
    assert same >= 0.8 * total, (same, total)


def test_compact_numbers_are_the_straight_lines(generator):
    straight, compact = generator.example(SEVERAL, "world", "-O1"), generator.example(COMPACT)
    assert straight.package.manifest["functions"].keys() == compact.package.manifest["functions"].keys()
    assert any(f.get("form") == "compact" for f in compact.package.manifest["functions"].values())
    _assert_same_numbers(straight.library, compact.library, compact.reference,
                         list(compact.package.manifest["functions"]), 5, 3)


def test_compact_form_matches_pinocchio(generator):
    assert_matches_pinocchio(generator.example(COMPACT), samples=20, seed=5)


def test_every_kernel_is_bitwise_casadis(tmp_path):
    """Each kernel as compact_c.py prints it computes what CasADi computes, bit for bit."""
    _, _, built = _built(SEVERAL, form="compact")
    kernels = {call.kernel.name(): call.kernel for b in built if b.compact is not None for call in b.compact.calls}
    source = "#include <math.h>\n" + "\n".join(kernel_source(k, "double").replace("static void", "void")
                                                for k in kernels.values())
    (tmp_path / "kernels.c").write_text(source)
    subprocess.run(["gcc", *STRICT_FLAGS, "-O2", "-shared", "-fPIC", str(tmp_path / "kernels.c"),
                    "-o", str(tmp_path / "kernels.so"), "-lm"], check=True, capture_output=True, text=True)
    lib = ctypes.CDLL(str(tmp_path / "kernels.so"))
    rng = np.random.default_rng(0)

    def pointer(a: np.ndarray):
        return a.ctypes.data_as(ctypes.POINTER(ctypes.c_double))

    assert len(kernels) > 10
    for name, kernel in kernels.items():
        inputs = [rng.normal(size=kernel.nnz_in(i)) + 2.0 for i in range(kernel.n_in())]
        outputs = [np.zeros(kernel.nnz_out(o)) for o in range(kernel.n_out())]
        getattr(lib, name)(*[pointer(a) for a in inputs], *[pointer(a) for a in outputs])
        expected = [np.array(r).ravel(order="F") for r in kernel.call([ca.DM(a) for a in inputs])]
        for got, want in zip(outputs, expected):
            assert np.array_equal(got, want), name


def _float_library(tmp_path, form: str) -> GeneratedLibrary:
    example = EXAMPLES[SEVERAL]
    loaded = load_robot(example.spec())
    package = generate_package(loaded, example.options(real="float", form=form,
                                                       functions=("omega", "lambda", "dynamics", "osc")), f"b{form}")
    folder = tmp_path / form
    write_folder(folder, package.files)
    library = compile_shared(folder, package.name, tmp_path / f"lib{form}" / f"lib{package.name}.so", "gcc",
                             (*STRICT_FLAGS, "-O1"))
    return GeneratedLibrary(library, package.manifest)


def test_single_precision_compact_numbers_are_the_straight_lines(generator, tmp_path):
    straight, compact = _float_library(tmp_path, "straight"), _float_library(tmp_path, "compact")
    reference = generator.example(SEVERAL, "world", "-O1").reference
    _assert_same_numbers(straight, compact, reference, ("omega", "lambda", "dynamics", "osc"), 5, 4,
                         float(np.finfo(np.float32).eps))


@pytest.mark.full
def test_talos_hands_and_feet_compact_matches_pinocchio_and_the_straight_lines(generator):
    """The humanoid the compact form is for (its default form), against Pinocchio and bitwise
    against the straight-line form of the same operations."""
    example = EXAMPLES["talos_hands_feet"]
    options = example.options()
    common = dict(task=options.task, extra_tasks=options.extra_tasks, optimisation="-O1")
    compact = generator.spec(example.spec(), "world", "talos_compact", form="compact", **common)
    straight = generator.spec(example.spec(), "world", "talos_straight", form="straight", **common)
    assert_matches_pinocchio(compact, samples=10, seed=2)
    _assert_same_numbers(straight.library, compact.library, compact.reference, ("omega", "lambda", "dynamics", "osc"),
                         3, 6)
    straight_ops = {key: f["ops"] for key, f in straight.package.manifest["functions"].items()}
    for key, f in compact.package.manifest["functions"].items():
        assert straight_ops[key] <= f["ops"] <= 1.03 * straight_ops[key], key  # 1.6-1.9% on the long ones
