"""C for the compact form (compact.py): each kernel once as a small C function, and each
function as its straight stages with the kernels' calls between them.

CasADi's code generator writes straight-line SX functions well, but a function that
calls others goes through its MX machinery: pointer arrays, a copy of every shared
argument per column of a map, a copy of every result, and a C function per stage; on
Talos' Ω that doubled the time. So this module writes the compact form itself, from the
same SX instructions CasADi would print, each printed as CasADi prints it (``casadi_sq``
as ``x*x``, ``2.*x``, constants as the doubles they are), so that every number is
bitwise what CasADi's C of the same operations gives. A kernel is ``static void
K(const real *x, const real *s, real *y)``; a mapped step is a loop over its columns.
The function keeps CasADi's signature, so the wrapper calls either form alike; its work
array carries each call's arguments and results, the rest lives in local variables.
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass

import casadi as ca

from .compact import CompactFunction, Scheduled, call_positions
from .errors import ModelError
from .lanes import OPCODE_NAMES
from .split import instruction_sources

#: How each opcode computes, as CasADi's C prints it.
_PRINT = {
    ca.OP_ADD: "({0}+{1})", ca.OP_SUB: "({0}-{1})", ca.OP_MUL: "({0}*{1})", ca.OP_DIV: "({0}/{1})",
    ca.OP_NEG: "(-{0})", ca.OP_SQ: "({0}*{0})", ca.OP_TWICE: "(2.*{0})", ca.OP_FABS: "fabs({0})",
    ca.OP_SQRT: "sqrt({0})", ca.OP_SIN: "sin({0})", ca.OP_COS: "cos({0})",
}
_MOVES = (ca.OP_INPUT, ca.OP_OUTPUT, ca.OP_CONST)

#: A compact function's statements (its own, not its kernels') per C function: gcc's time
#: grows faster than linearly with a function's length, so a long one is cut into parts of
#: this many, called in turn; the values one part leaves to a later one go through the
#: work array.
PART_STATEMENTS = 1000


def package_source(functions: list[tuple[str, CompactFunction]], real: str) -> tuple[str, dict[str, int]]:
    """The C of every compact function of a package, each kernel once, and the work array
    each function needs (by name)."""
    written: set[str] = set()
    parts, work = [], {}
    for name, code in functions:
        for call in code.calls:
            if call.kernel.name() not in written:
                written.add(call.kernel.name())
                parts.append(kernel_source(call.kernel, real))
        text, work[name] = function_source(name, code, real)
        parts.append(text)
    return "\n".join(parts), work


def kernel_source(kernel: ca.Function, real: str) -> str:
    """``static void K(const real *x0, …, real *y0, …)``: the kernel's instructions."""
    order = list(range(kernel.n_instructions()))
    (body,), _ = _statements(kernel, order, lambda i, nz: f"x{i}[{nz}]", lambda o, nz: f"y{o}[{nz}]")
    parameters = [f"const {real} *x{i}" for i in range(kernel.n_in())] + [f"{real} *y{o}" for o in range(kernel.n_out())]
    read = {kernel.instruction_input(k)[0] for k in order if kernel.instruction_id(k) == ca.OP_INPUT}
    unused = [f"  (void)x{i};" for i in range(kernel.n_in()) if i not in read]  # a step that ignores it here
    unused += [f"  (void)y{o};" for o in range(kernel.n_out()) if kernel.nnz_out(o) == 0]
    return "\n".join([f"static void {kernel.name()}({', '.join(parameters)})", "{",
                      *_declarations(real, body.locals), *unused, *body.lines, "}", ""])


def function_source(name: str, code: CompactFunction, real: str) -> tuple[str, int]:
    """The function with CasADi's signature (its stages' statements in order, each call
    where its stage ends) and the work array it needs: its calls' arguments and results,
    and the values that cross from one part of it to a later one."""
    layout = _layout(code)

    def read(i: int, nz: int) -> str:
        return f"arg[{i}][{nz}]" if i < code.n_in else f"w[{layout.place[('in', i)] + nz}]"

    def write(o: int, nz: int) -> str:
        return f"res[{o}][{nz}]" if o < code.n_out else f"w[{layout.place[('out', o)] + nz}]"

    order = code.order
    calls_at: dict[int, list[str]] = {}
    for c, at in enumerate(call_positions(code)):
        calls_at.setdefault(at, []).append(_call(code, code.calls[c], layout.place))
    parts, spills = _statements(code.whole, order, read, write, calls_at, layout.aliased, PART_STATEMENTS, layout.size)
    head = f"static int {name}(const {real} **arg, {real} **res, int *iw, {real} *w, int mem)"
    work = layout.size + spills
    if len(parts) == 1:
        return "\n".join([head, "{", *_body(parts[0], real), "  (void)iw;", "  (void)mem;", "  return 0;", "}", ""]), work
    lines = []
    for index, piece in enumerate(parts):
        lines += [f"static void {name}_part{index}(const {real} **arg, {real} **res, {real} *w)", "{",
                  *_body(piece, real), "  (void)arg;", "  (void)res;", "}", ""]
    lines += [head, "{", *[f"  {name}_part{index}(arg, res, w);" for index in range(len(parts))],
              "  (void)iw;", "  (void)mem;", "  return 0;", "}", ""]
    return "\n".join(lines), work


def _body(piece: _Part, real: str) -> list[str]:
    return [*_declarations(real, piece.locals), *(["  int j;"] if piece.loops else []), *piece.lines]


def _call(code: CompactFunction, call: Scheduled, place: dict) -> str:
    f = code.whole
    pointers = []
    for g, o in enumerate(call.arguments):
        stride = f.size_out(o)[0] if call.mapped[g] else 0
        pointers.append(_pointer(place[("out", o)], stride))
    for i in call.results:
        pointers.append(_pointer(place[("in", i)], f.size_in(i)[0] if call.columns else 0))
    statement = f"{call.kernel.name()}({', '.join(pointers)});"
    if not call.columns:
        return f"  {statement}"
    return f"  for (j = 0; j < {call.columns}; ++j) {statement}"


def _pointer(offset: int, stride: int) -> str:
    return f"w + {offset}" + (f" + {stride} * j" if stride else "")


@dataclass(frozen=True)
class _Layout:
    place: dict  # ("out", o) or ("in", i) of the whole function → its first entry in the work array
    size: int
    aliased: frozenset  # the arguments (outputs of the whole function) read where an earlier call left them


def _layout(code: CompactFunction) -> _Layout:
    """Where each call's arguments and results lie in the work array, its size, and the
    arguments that need no writing: those that are an earlier call's results entry for
    entry (a task map carried from body to body, a factor's running sums) are read where
    that call left them. A region lives from its first write to its last read; regions
    whose lives do not meet share the array (first fit), so it stays a few kilobytes."""
    f = code.whole
    ops = [f.instruction_id(k) for k in range(f.n_instructions())]
    sources = instruction_sources(f, ops)
    order = code.order
    position = {k: p for p, k in enumerate(order)}
    writes: dict[int, dict[int, int]] = {}  # output → nz → the instruction it copies
    first_write: dict[int, int] = {}
    last_read: dict[int, int] = {}
    for k, op in enumerate(ops):
        if op == ca.OP_OUTPUT:
            o, nz = f.instruction_output(k)
            writes.setdefault(o, {})[nz] = sources[k][0]
            first_write[o] = min(first_write.get(o, position[k]), position[k])
    for k in range(len(ops)):  # an input's entries are read where they are used (_statements)
        for v in sources[k]:
            if ops[v] == ca.OP_INPUT:
                i = f.instruction_input(v)[0]
                last_read[i] = max(last_read.get(i, -1), position[k])
    at = call_positions(code)
    # Times: an instruction at position p is (p, 1, 0), call c made before it (p, 0, c).
    aliased, alias_of, ends = set(), {}, {}
    for c, call in enumerate(code.calls):
        for o in call.arguments:
            alias = _alias(f, ops, writes.get(o, {}), f.nnz_out(o), code.n_in)
            if alias is not None:
                aliased.add(o)
                alias_of[o] = alias
                ends[alias[0]] = max(ends.get(alias[0], (-1, 0, 0)), (at[c], 0, c))
    intervals = []  # (start, end, key, size)
    for c, call in enumerate(code.calls):
        made = (at[c], 0, c)
        for o in call.arguments:
            if o not in aliased and f.nnz_out(o):
                intervals.append(((first_write[o], 1, 0), made, ("out", o), f.nnz_out(o)))
        for i in call.results:
            end = max(made, (last_read.get(i, -1), 1, 0), ends.get(i, made))
            intervals.append((made, end, ("in", i), f.nnz_in(i)))
    place, size = _first_fit(intervals)
    for o in call_arguments(code):
        if o in aliased:
            place[("out", o)] = place[("in", alias_of[o][0])] + alias_of[o][1]
        place.setdefault(("out", o), 0)  # an empty argument
    for call in code.calls:
        for i in call.results:
            place.setdefault(("in", i), 0)
    return _Layout(place, max(1, size), frozenset(aliased))


def call_arguments(code: CompactFunction) -> list[int]:
    return [o for call in code.calls for o in call.arguments]


def _first_fit(intervals: list) -> tuple[dict, int]:
    """Offsets for regions live from ``start`` to ``end`` (inclusive), none of two live at
    once overlapping: each placed at the lowest free offset where it fits."""
    place, live, size = {}, [], 0  # live: (end, offset, length)
    for start, end, key, length in sorted(intervals, key=lambda item: item[0]):
        live = [region for region in live if region[0] >= start]
        taken = sorted((offset, offset + n) for _, offset, n in live)
        offset = 0
        for lo, hi in taken:
            if offset + length <= lo:
                break
            offset = max(offset, hi)
        place[key] = offset
        live.append((end, offset, length))
        size = max(size, offset + length)
    return place, size


def _alias(f: ca.Function, ops: list[int], writes: dict[int, int], size: int, n_in: int) -> tuple[int, int] | None:
    """(input, first entry) where the argument's entries are that call result's, in order."""
    if size == 0 or len(writes) != size:
        return None
    first = writes[0]
    if ops[first] != ca.OP_INPUT or f.instruction_input(first)[0] < n_in:
        return None
    i, start = f.instruction_input(first)
    for nz in range(size):
        v = writes[nz]
        if ops[v] != ca.OP_INPUT or tuple(f.instruction_input(v)) != (i, start + nz):
            return None
    return i, start


@dataclass(frozen=True)
class _Part:
    lines: tuple[str, ...]
    locals: int
    loops: bool  # it has a call in a loop (and so needs the loop variable)


def _statements(f: ca.Function, order: list[int], read, write, insert: dict[int, list[str]] | None = None,
                skip: frozenset = frozenset(), part: int = 0, spill: int = 0) -> tuple[list[_Part], int]:
    """One statement per instruction of ``f`` in ``order`` (``insert[p]``'s lines before
    position p; no writes of the outputs ``skip``), in parts of at most ``part`` positions
    (0: one part). A value lives in a local ``a<k>`` of its part, freed after its last
    reader, or, where a later part reads it, in the work array from ``w[spill]`` on. The
    parts and the number of work entries they use from ``spill`` on."""
    ops = [f.instruction_id(k) for k in range(f.n_instructions())]
    sources = instruction_sources(f, ops)
    skipped = {k for k in order if ops[k] == ca.OP_OUTPUT and f.instruction_output(k)[0] in skip}
    last: dict[int, int] = {}
    for position, k in enumerate(order):
        if k not in skipped:
            for v in sources[k]:
                last[v] = position
    part_of = (lambda p: p // part) if part else (lambda p: 0)
    slot: dict[int, tuple[str, int]] = {}  # a value → ("a", local), ("w", work entry after ``spill``), ("read", 0)
    reads: dict[int, str] = {}  # an input's entry, read where it is used
    free: dict[str, list[int]] = {"a": [], "w": []}  # heaps of the free slots
    counts = {"a": 0, "w": 0}
    parts: list[_Part] = []
    lines: list[str] = []
    insert = insert or {}

    def close() -> None:
        parts.append(_Part(tuple(lines), counts["a"], any("for (j" in line for line in lines)))
        lines.clear()
        free["a"].clear()
        counts["a"] = 0

    def name(v: int) -> str:
        kind, index = slot[v]
        if kind == "read":
            return reads[v]
        return f"a{index}" if kind == "a" else f"w[{spill + index}]"

    for position, k in enumerate(order):
        if position and part_of(position) != part_of(position - 1):
            close()
        lines.extend(insert.get(position, []))
        if k in skipped:
            continue
        op = ops[k]
        args = [name(v) for v in sources[k]]
        for v in set(sources[k]):
            if last[v] == position and slot[v][0] != "read":
                heapq.heappush(free[slot[v][0]], slot[v][1])
        if op == ca.OP_OUTPUT:
            lines.append(f"  {write(*f.instruction_output(k))}={args[0]};")
            continue
        if k not in last:
            continue  # a value nothing reads
        if op == ca.OP_INPUT:  # read where it is used: no statement, no local
            slot[k], reads[k] = ("read", 0), read(*f.instruction_input(k))
            continue
        kind = "w" if part_of(last[k]) != part_of(position) else "a"
        if free[kind]:
            slot[k] = (kind, heapq.heappop(free[kind]))
        else:
            slot[k] = (kind, counts[kind])
            counts[kind] += 1
        if op == ca.OP_CONST:
            value = _literal(f, f.instruction_constant(k))
        elif op in _PRINT:
            value = _PRINT[op].format(*args)
        else:
            raise ModelError(f"{f.name()}: the compact form cannot print the operation "
                             f"{OPCODE_NAMES.get(op, str(op))}; generate with --form straight")
        lines.append(f"  {name(k)}={value};")
    lines.extend(insert.get(len(order), []))
    close()
    return parts, counts["w"]


def _literal(f: ca.Function, value: float) -> str:
    if not math.isfinite(value):
        raise ModelError(f"{f.name()}: a constant {value!r} has no C literal; generate with --form straight")
    text = repr(float(value))
    return text if any(c in text for c in ".en") else text + "."


def _declarations(real: str, count: int, per_line: int = 12) -> list[str]:
    names = [f"a{k}" for k in range(count)]
    return [f"  {real} {', '.join(names[k:k + per_line])};" for k in range(0, len(names), per_line)]
