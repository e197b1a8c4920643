"""Long functions cut into stages (split.py): the same numbers, the same operation count,
and C that the compiler's time grows with linearly."""

from __future__ import annotations

import casadi as ca
import numpy as np

from osc_codegen.catalog import GenerationOptions
from osc_codegen.examples import EXAMPLES
from osc_codegen.functions import build_functions
from osc_codegen.model import load_robot

from helpers import STAGED, assert_matches_pinocchio


def _panda(stage_operations: int):
    chain = load_robot(EXAMPLES["panda"].spec()).chain
    return build_functions(chain, GenerationOptions(functions=("dynamics", "osc", "jtf"),
                                                    stage_operations=stage_operations), "panda")


def test_staged_function_computes_exactly_what_the_traced_one_does():
    flat, staged = _panda(0), _panda(1000)
    rng = np.random.default_rng(31)
    for a, b in zip(flat, staged):
        args = [rng.normal(size=a.function.sparsity_in(i).shape) for i in range(a.function.n_in())]
        for x, y in zip(a.function.call(args), b.function.call(args)):
            np.testing.assert_array_equal(np.array(x), np.array(y))  # the same operations in the same order


def test_staging_cuts_only_long_functions_and_keeps_their_operation_count():
    flat, staged = _panda(0), _panda(1000)
    assert [b.ops for b in flat] == [b.ops for b in staged]
    kinds = {b.spec.key: b.function.is_a("MXFunction") for b in staged}
    assert kinds == {"dynamics": True, "osc": True, "jtf": False}  # jtf has 400 operations
    assert not any(b.function.is_a("MXFunction") for b in flat)


def test_default_leaves_a_seven_joint_arm_in_one_block(generator):
    manifest = generator.example("panda").package.manifest
    assert manifest["staged"] == [] and manifest["stage_operations"] == 10000


def test_staged_c_matches_pinocchio(generator):
    g = generator.example(STAGED, "world", "-O1")
    assert "dynamics" in g.package.manifest["staged"]
    assert_matches_pinocchio(g, 100, seed=32)


def test_the_last_stage_writes_the_outputs_whole():
    # Gathered entry by entry in MX, each output entry would be one guarded copy in C
    # (gcc calls memcpy for each); from the last stage, each output is one block copy.
    for b in _panda(1000):
        if b.function.is_a("MXFunction"):
            f = b.function
            calls = [k for k in range(f.n_instructions()) if f.instruction_id(k) == ca.OP_CALL]
            assert f.n_instructions() == f.n_in() + len(calls) + f.n_out()
            assert f.instruction_id(f.n_instructions() - 1) == ca.OP_OUTPUT
