"""Lane-parallel twins of the generated functions (``--batch``): the same operations on
LANES robots at once.

CasADi's C computes one robot per call, one operation per statement. A batch twin
replays the SX function's own instruction list (CasADi's algorithm, in order, as
split.py walks it) with every value a vector of LANES numbers, one lane per robot:
the same operations in the same order in the same precision, so each lane's result
is bitwise the scalar function's where sin and cos are libm's per lane (no contraction
under the strict flags), and within a few ulps of it with glibc's vector sin and cos.
Each statement is a macro of the generated C (``NAME_MUL(a3, a1, a2);``), defined there
once as GNU C vector arithmetic; the portable build compiles no kernel (its twins call
the scalar function per robot, which no lane-parallel C99 beat). Only glibc's vector
functions take vectors by value, where their instruction set is enabled (``-Wpsabi``).

A function that split.py cuts into stages for the compiler is replayed from the whole SX
function it was cut from, cut at the same instructions: one kernel function per stage,
the work slots an array the stages share (in memory, as the MX function's work vector
is), so the compiler's time stays linear here too. A function left whole keeps its
slots in local variables.

Only the operations today's functions use are supported; any other opcode is refused
here, at generation time, by name.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca

from .errors import ModelError

#: The opcodes a twin replays, with the C macro each becomes (``NAME_<macro>``) and its arity.
#: INPUT, OUTPUT and CONST move values; the rest compute.
BINARY = {ca.OP_ADD: "ADD", ca.OP_SUB: "SUB", ca.OP_MUL: "MUL", ca.OP_DIV: "DIV"}
UNARY = {ca.OP_NEG: "NEG", ca.OP_SQ: "SQ", ca.OP_TWICE: "TWICE", ca.OP_FABS: "FABS", ca.OP_SIN: "SIN",
         ca.OP_COS: "COS"}
MOVES = (ca.OP_INPUT, ca.OP_OUTPUT, ca.OP_CONST)
SUPPORTED = frozenset((*BINARY, *UNARY, *MOVES))

#: The name of every opcode, for the refusal (``OP_SQRT`` for 10).
OPCODE_NAMES = {getattr(ca, n): n for n in dir(ca) if n.startswith("OP_") and isinstance(getattr(ca, n), int)}

#: The input CasADi's functions take as the numerator of every reciprocal (functions.build_functions):
#: the scalar wrapper passes 1, so the twin sets it to 1 in every lane.
ONE = "one"


@dataclass(frozen=True)
class LaneKernel:
    """The body of one function's lane kernel: its work slots and its statements, stage by stage.

    ``inputs`` and ``results`` are the kernel's pointer parameters in CasADi's order, each
    LANES robots' blocks one after the other (the batch layout itself, so a full group is
    read and written where it lies): the inputs without ``one``, and the outputs followed
    by the factor outputs where the function factors Omega. The kernel first transposes each
    input it reads into one vector per entry (``v_q``: entry k of every lane's block of q),
    the statements read and write those vectors (``IN(a3, v_q, k)``, ``OUT(v_lambda, k, a7)``)
    and the kernel last transposes the results' vectors back into the lanes' blocks: whole
    tiles of LANES entries by LANES robots in registers (:func:`transpose_stages`), not one
    number at a time. With one stage the slots are local variables ``a0, a1, ...``; with
    several they are ``w[0], w[1], ...`` of one array of ``slots`` vectors that every stage
    reads and writes."""

    inputs: tuple[tuple[str, int], ...]  # (name, entries)
    results: tuple[tuple[str, int], ...]  # (name, entries)
    slots: int  # the work slots (CasADi's own slot reuse)
    stages: tuple[tuple[str, ...], ...]  # per stage, one macro call per instruction, without the NAME_ prefix
    operations: int  # instructions that compute (not INPUT, OUTPUT or CONST)
    unused: tuple[tuple[str, ...], ...] = ()  # per stage, the parameters it does not use (e.g. tau0 where TASK_DIM = NV)

    def __post_init__(self) -> None:
        if not self.stages or any(not stage for stage in self.stages):
            raise ValueError("a lane kernel has at least one stage and no empty one")

    @property
    def staged(self) -> bool:
        return len(self.stages) > 1

    @property
    def read(self) -> tuple[tuple[str, int], ...]:
        """The inputs some stage reads (only those are transposed into vectors)."""
        return tuple((n, size) for n, size in self.inputs if not all(n in unused for unused in self.unused))

    @property
    def locals(self) -> tuple[str, ...]:
        """The local variables of a kernel in one stage (none where the slots are an array)."""
        return () if self.staged else tuple(f"a{s}" for s in range(self.slots))


def lane_kernel(function: ca.Function, starts: tuple[int, ...] = (0,)) -> LaneKernel:
    """The lane kernel of an SX function, cut into stages at the instructions ``starts``
    (split.stage_starts), or :class:`ModelError` naming an opcode it cannot replay."""
    if not function.is_a("SXFunction"):
        raise ModelError(f"{function.name()}: a batch twin replays an SX function's instructions; "
                         f"this one is {function.class_name()}")
    for i in range(function.n_in()):
        _dense(function, function.name_in(i), function.nnz_in(i), function.numel_in(i))
    for i in range(function.n_out()):
        _dense(function, function.name_out(i), function.nnz_out(i), function.numel_out(i))
    n = function.n_instructions()
    ops = [function.instruction_id(k) for k in range(n)]
    unknown = sorted({op for op in ops if op not in SUPPORTED})
    if unknown:
        names = ", ".join(OPCODE_NAMES.get(op, str(op)) for op in unknown)
        raise ModelError(f"{function.name()}: --batch cannot replay the operation(s) {names}; it supports "
                         f"{', '.join(OPCODE_NAMES[op] for op in sorted(SUPPORTED))}")
    slot = "w[{}]".format if len(starts) > 1 else "a{}".format
    slots = 0
    statements, uses = [], []  # uses: the parameter each instruction reads or writes, if any
    written = {i: set() for i in range(function.n_out())}
    for k, op in enumerate(ops):
        if op == ca.OP_OUTPUT:
            (source,) = function.instruction_input(k)
            i, nz = function.instruction_output(k)
            written[i].add(nz)
            uses.append(function.name_out(i))
            statements.append(f"OUT({vectors(function.name_out(i))}, {nz}, {slot(source)})")
            continue
        out = slot(function.instruction_output(k)[0])
        slots = max(slots, function.instruction_output(k)[0] + 1)
        if op == ca.OP_INPUT:
            i, nz = function.instruction_input(k)
            name = function.name_in(i)
            uses.append(None if name == ONE else name)
            statements.append(f"SET({out}, 1.0)" if name == ONE else f"IN({out}, {vectors(name)}, {nz})")
        elif op == ca.OP_CONST:
            uses.append(None)
            statements.append(f"SET({out}, {_literal(function, function.instruction_constant(k))})")
        else:
            args = ", ".join(slot(s) for s in function.instruction_input(k))
            uses.append(None)
            statements.append(f"{BINARY.get(op) or UNARY[op]}({out}, {args})")
    for i in range(function.n_out()):
        if len(written[i]) != function.nnz_out(i):
            raise ModelError(f"{function.name()}: output {function.name_out(i)} is not written entry by entry")
    inputs = tuple((function.name_in(i), int(function.nnz_in(i))) for i in range(function.n_in())
                   if function.name_in(i) != ONE)
    results = tuple((function.name_out(i), int(function.nnz_out(i))) for i in range(function.n_out()))
    bounds = (*starts, n)
    stages = tuple(tuple(statements[a:b]) for a, b in zip(bounds, bounds[1:]))
    parameters = [name for name, _ in inputs + results]
    unused = tuple(tuple(p for p in parameters if p not in set(uses[a:b])) for a, b in zip(bounds, bounds[1:]))
    return LaneKernel(inputs, results, slots, stages, sum(op not in MOVES for op in ops), unused)


def vectors(name: str) -> str:
    """The kernel's array of one vector per entry of a parameter (``v_q`` for q)."""
    return f"v_{name}"


def transpose_stages(lanes: int) -> tuple[tuple[int, int, tuple[int, ...], tuple[int, ...]], ...]:
    """The shuffles that transpose LANES vectors of LANES numbers in place: per step
    ``(i, j, first, second)``, rows i and j become ``shuffle(r[i], r[j], first)`` and
    ``shuffle(r[i], r[j], second)`` (indices past LANES pick from r[j]).

    Step b swaps bit b of the row with bit b of the lane (row i keeps its lanes with that
    bit clear and takes row j's there), so after log2(LANES) steps entry (row, lane) holds
    (lane, row). Each shuffle is one or two instructions on x86 (vperm2f128, vshufps,
    vunpcklpd, or a blend of a lane-duplicating permute): 32 for 8 × 8 floats, against
    one load or store and one insert or extract per number for entry-by-entry gathers."""
    if lanes < 2 or lanes & (lanes - 1):
        raise ValueError(f"a transposition needs a power of two of at least 2 lanes, not {lanes}")
    steps = []
    bit = 1
    while bit < lanes:
        first = tuple(lane if not lane & bit else lanes + (lane ^ bit) for lane in range(lanes))
        second = tuple(lane | bit if not lane & bit else lanes + lane for lane in range(lanes))
        steps += [(i, i | bit, first, second) for i in range(lanes) if not i & bit]
        bit <<= 1
    return tuple(steps)


def _dense(function: ca.Function, name: str, nnz: int, numel: int) -> None:
    if nnz != numel:
        raise ModelError(f"{function.name()}: {name} is sparse ({nnz} of {numel} entries); a batch twin "
                         "lays every entry of every robot out, so it needs dense arguments")


def _literal(function: ca.Function, value: float) -> str:
    """A constant as a C double literal that reads back as the same double (the real type's
    conversion then rounds it exactly as CasADi's ``a=<literal>;`` does)."""
    if not math.isfinite(value):
        raise ModelError(f"{function.name()}: a constant {value!r} has no C literal; --batch cannot replay it")
    return repr(float(value))


def declarations(names: tuple[str, ...], per_line: int = 12) -> list[str]:
    """The locals, ``per_line`` to a declaration (CasADi's own layout)."""
    return [", ".join(names[k:k + per_line]) for k in range(0, len(names), per_line)]


__all__ = ["LaneKernel", "SUPPORTED", "lane_kernel", "declarations", "transpose_stages", "vectors"]
