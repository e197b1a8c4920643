"""Long functions as a chain of stages, so that the C compiler's time stays linear.

A traced function is one straight-line block of tens of thousands of operations
for a long chain. gcc's register allocation is quadratic in such a block (a
dynamics function of 48 joints, 43,000 operations, takes 42 s at -O2; of 24,
9 s), while the same operations cut into blocks of a few thousand compile in
about linear time. :func:`split_function` cuts the function's own instruction
sequence (CasADi's algorithm, in order) into as few equal stages of at most
``limit`` operations as it can: each stage is an SX function of the inputs and
of the values that earlier stages computed and it reads; an MX function calls
them in turn. Every operation is still computed once, in the same order; only
the values that cross a cut go through the work vector. The last stage writes the
function's outputs itself, whole vectors, so the MX function ends with one block
copy per output: gathering them entry by entry in MX costs one guarded copy per
entry, which gcc turns into a call of memcpy each (Talos' four-frame Ω: 1,095
calls, a third of the function's time). Functions within the limit are left alone.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import casadi as ca

from .catalog import STAGE_OPERATIONS

_NOT_OPERATIONS = {ca.OP_INPUT, ca.OP_OUTPUT, ca.OP_CONST, ca.OP_PARAMETER}


@dataclass
class _Stage:
    instructions: list[int] = field(default_factory=list)
    imports: list[int] = field(default_factory=list)  # values (producing instructions) from earlier stages
    exports: list[int] = field(default_factory=list)  # values later stages or the outputs read


def split_function(function: ca.Function, limit: int = STAGE_OPERATIONS) -> ca.Function:
    """``function`` as equal stages of at most ``limit`` operations each (itself if it has
    no more, if ``limit`` is 0, or if it is not an SX function)."""
    plan = _plan(function, limit)
    if plan is None:
        return function
    ops, stage_of, stages = plan
    sources = instruction_sources(function, ops)
    _link(ops, sources, stage_of, stages)
    return _compose(function, ops, sources, stages)


def stage_starts(function: ca.Function, limit: int = STAGE_OPERATIONS) -> tuple[int, ...]:
    """The instruction at which each stage of :func:`split_function` begins: ``(0,)`` for a
    function it leaves whole. The batch twins (lanes.py) cut their kernels here too."""
    plan = _plan(function, limit)
    if plan is None:
        return (0,)
    _, stage_of, _ = plan
    return tuple(k for k in range(len(stage_of)) if k == 0 or stage_of[k] != stage_of[k - 1])


def _plan(function: ca.Function, limit: int) -> tuple[list[int], list[int], list[_Stage]] | None:
    """The opcodes, each instruction's stage and the stages, or None where the function stays whole."""
    if limit <= 0 or not function.is_a("SXFunction"):
        return None
    ops = [function.instruction_id(k) for k in range(function.n_instructions())]
    total = sum(op not in _NOT_OPERATIONS for op in ops)
    if total <= limit:
        return None
    return (ops, *_cut(ops, _per_stage(total, limit)))


def _per_stage(total: int, limit: int) -> int:
    """Operations per stage: as few equal stages of at most ``limit`` as hold ``total``."""
    return -(-total // -(-total // limit))


def instruction_sources(function: ca.Function, ops: list[int]) -> list[list[int]]:
    """For each instruction, the instructions whose values it reads (through the work slots)."""
    last_writer: dict[int, int] = {}
    sources = []
    for k, op in enumerate(ops):
        if op == ca.OP_INPUT:
            sources.append([])
        else:
            sources.append([last_writer[slot] for slot in function.instruction_input(k)])
        if op != ca.OP_OUTPUT:
            last_writer[function.instruction_output(k)[0]] = k
    return sources


def _cut(ops: list[int], limit: int) -> tuple[list[int], list[_Stage]]:
    stage_of, stages, count = [], [_Stage()], 0
    for k, op in enumerate(ops):
        if op not in _NOT_OPERATIONS:
            if count == limit:
                stages.append(_Stage())
                count = 0
            count += 1
        stages[-1].instructions.append(k)
        stage_of.append(len(stages) - 1)
    return stage_of, stages


def _link(ops: list[int], sources: list[list[int]], stage_of: list[int], stages: list[_Stage]) -> None:
    """Which values cross a cut. The outputs belong to the last stage, wherever CasADi's
    sequence writes them. Inputs and constants never cross: each stage reads the inputs
    itself and writes its own constants."""
    last = len(stages) - 1
    for k, reads in enumerate(sources):
        reader = last if ops[k] == ca.OP_OUTPUT else stage_of[k]
        for v in reads:
            if ops[v] in (ca.OP_INPUT, ca.OP_CONST) or stage_of[v] == reader:
                continue
            if v not in stages[reader].imports:
                stages[reader].imports.append(v)
            if v not in stages[stage_of[v]].exports:
                stages[stage_of[v]].exports.append(v)


def _compose(function: ca.Function, ops: list[int], sources: list[list[int]], stages: list[_Stage]) -> ca.Function:
    """The stages as SX functions, called in turn by one MX function of the same signature.
    A stage takes the inputs and, whole, the output vector of each earlier stage it reads
    from: the MX function passes those vectors where they lie, with no copy. The last
    stage's outputs are the function's."""
    name = function.name()
    inputs_sx = [ca.SX.sym(function.name_in(i), function.sparsity_in(i)) for i in range(function.n_in())]
    inputs_mx = [ca.MX.sym(function.name_in(i), function.sparsity_in(i)) for i in range(function.n_in())]

    def leaf(v: int) -> ca.SX:
        """An input's nonzero or a constant."""
        if ops[v] == ca.OP_INPUT:
            i, nz = function.instruction_input(v)
            return inputs_sx[i].nz[nz]
        return ca.SX(function.instruction_constant(v))

    where: dict[int, tuple[int, int]] = {}  # a value → (the stage that exports it, its place there)
    results: list[ca.MX] = []  # each earlier stage's output vector
    for index, stage in enumerate(stages):
        sources_of = sorted({where[v][0] for v in stage.imports})
        earlier = {p: ca.SX.sym(f"stage{p}", len(stages[p].exports)) for p in sources_of}
        expression: dict[int, ca.SX] = {v: earlier[where[v][0]][where[v][1]] for v in stage.imports}
        for k in stage.instructions:
            op = ops[k]
            if op in (ca.OP_INPUT, ca.OP_CONST, ca.OP_OUTPUT):
                continue
            args = [expression[v] if v in expression else leaf(v) for v in sources[k]]
            expression[k] = ca.SX.binary(op, *args) if len(args) == 2 else ca.SX.unary(op, args[0])
        if index < len(stages) - 1:
            outputs = [ca.vertcat(*[expression[v] for v in stage.exports])]
        else:
            outputs = _outputs(function, ops, sources, lambda v, known=expression: known[v] if v in known else leaf(v))
        stage_function = ca.Function(f"{name}_stage{index}", [*inputs_sx, *earlier.values()], outputs)
        called = stage_function.call([*inputs_mx, *[results[p] for p in sources_of]])
        results.append(called[0])
        for j, v in enumerate(stage.exports):
            where[v] = (index, j)
    return ca.Function(name, inputs_mx, called, function.name_in(), function.name_out())


def _outputs(function: ca.Function, ops: list[int], sources: list[list[int]],
             value: Callable[[int], ca.SX]) -> list[ca.SX]:
    """The function's outputs, each nonzero the ``value`` of the instruction it copies."""
    entries: list[list[ca.SX]] = [[ca.SX(0.0)] * function.nnz_out(i) for i in range(function.n_out())]
    for k, op in enumerate(ops):
        if op == ca.OP_OUTPUT:
            i, nz = function.instruction_output(k)
            entries[i][nz] = value(sources[k][0])
    return [ca.SX(function.sparsity_out(i), ca.vertcat(*column)) for i, column in enumerate(entries)]
