"""Lane-parallel twins of the generated functions (``--batch``): the same operations on
LANES robots at once.

CasADi's C computes one robot per call, one operation per statement. A batch twin
replays the SX function's own instruction list (CasADi's algorithm, in order, as
split.py walks it) with every value a vector of LANES numbers, one lane per robot:
the same operations in the same order in the same precision, so each lane's result
is bitwise the scalar function's (libm's sin and cos per lane, no contraction under
the strict flags). Each statement is a macro of the generated C (``NAME_MUL(a3, a1,
a2);``), defined there once as GNU C vector arithmetic or, in the portable build, as a
plain loop over the lanes; the macros never pass a vector by value (``-Wpsabi``).

Only the operations today's functions use are supported; any other opcode is refused
here, at generation time, by name. Functions cut into stages (an MX function of SX
stages, split.py) are refused by the caller (render.py).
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
    """The body of one function's lane kernel: its local vectors and its statements.

    ``inputs`` and ``results`` are the kernel's pointer parameters in CasADi's order
    (each an array of lane vectors, one per entry): the inputs without ``one``, and
    the outputs followed by the factor outputs where the function factors Ω."""

    inputs: tuple[tuple[str, int], ...]  # (name, entries)
    results: tuple[tuple[str, int], ...]  # (name, entries)
    locals: tuple[str, ...]  # the work slots a0, a1, ... (CasADi's own slot reuse)
    statements: tuple[str, ...]  # one macro call per instruction, without the NAME_ prefix
    operations: int  # instructions that compute (not INPUT, OUTPUT or CONST)
    unused: tuple[str, ...] = ()  # inputs no instruction reads (e.g. tau0 where TASK_DIM = NV)


def lane_kernel(function: ca.Function) -> LaneKernel:
    """The lane kernel of an SX function, or :class:`ModelError` naming an opcode it cannot replay."""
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
    slots = 0
    statements = []
    written = {i: set() for i in range(function.n_out())}
    read = set()
    for k, op in enumerate(ops):
        if op == ca.OP_OUTPUT:
            (slot,) = function.instruction_input(k)
            i, nz = function.instruction_output(k)
            written[i].add(nz)
            statements.append(f"OUT({function.name_out(i)}[{nz}], a{slot})")
            continue
        (out,) = function.instruction_output(k)[:1]
        slots = max(slots, out + 1)
        if op == ca.OP_INPUT:
            i, nz = function.instruction_input(k)
            name = function.name_in(i)
            read.add(name)
            statements.append(f"SET(a{out}, 1.0)" if name == ONE else f"IN(a{out}, {name}[{nz}])")
        elif op == ca.OP_CONST:
            statements.append(f"SET(a{out}, {_literal(function, function.instruction_constant(k))})")
        else:
            args = ", ".join(f"a{s}" for s in function.instruction_input(k))
            statements.append(f"{BINARY.get(op) or UNARY[op]}(a{out}, {args})")
    for i in range(function.n_out()):
        if len(written[i]) != function.nnz_out(i):
            raise ModelError(f"{function.name()}: output {function.name_out(i)} is not written entry by entry")
    inputs = tuple((function.name_in(i), int(function.nnz_in(i))) for i in range(function.n_in())
                   if function.name_in(i) != ONE)
    results = tuple((function.name_out(i), int(function.nnz_out(i))) for i in range(function.n_out()))
    return LaneKernel(inputs, results, tuple(f"a{s}" for s in range(slots)), tuple(statements),
                      sum(op not in MOVES for op in ops), tuple(name for name, _ in inputs if name not in read))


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


__all__ = ["LaneKernel", "SUPPORTED", "lane_kernel", "declarations"]
