"""The compact form: the sweeps' regular steps as small functions that the code calls.

Straight-line code for a humanoid is hundreds of kilobytes of machine code read once
per call; the instruction cache, not the arithmetic, then sets the speed, and the C
compiler's time grows with it. Most of it is regular: the same step (a task map carried
through a body, a block of Ω's products, a block of the stacked factor) taken again and
again on other numbers. A recursion marks such a step with :func:`kernel`; while a
:class:`Calls` records (:func:`recording`), the step is traced once as a small CasADi
function of its symbolic entries (a *kernel*) and each use becomes a call of it.

A kernel is specialised on the constants among its arguments, which fold as they do in
straight-line code (a joint's turn, a body's placement, a leaf's inertia), so a call costs
what the step costs inline; bodies and blocks of the same structure share it. The
symbolic entries are its arguments. :func:`compose` then gives each call a stage (the
longest chain of calls before it): the function's own instructions run stage by stage,
each call where the values it needs are ready (compact_c.py writes that C). The same
operations written out, in that order, are :class:`Flattened`, which the batch twins
replay (lanes.py).
"""

from __future__ import annotations

import bisect
import functools
import heapq
from collections.abc import Callable, Hashable, Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import dataclass, fields, is_dataclass

import casadi as ca

from .split import instruction_sources

# An argument entry the kernel folds in (the number), or takes as an argument (ARGUMENT);
# MIXED: a mapped step's entry that is a number in some columns only.
ARGUMENT = "x"
MIXED = "mixed"


@dataclass(frozen=True)
class Kernel:
    """One traced step. ``function`` has one input per argument of the step (its entries
    the kernel takes, one column's for a mapped argument) and one output per item of the
    step's result (its computed entries). ``results`` says, per item and entry, where the
    entry comes from: ``("out", i)`` the output's entry i, ``("arg", g, j)`` argument g's
    entry j passed through, or ``("const", value)``; ``shapes`` are the items' shapes (one
    column's for a mapped step), as _flatten describes them."""

    function: ca.Function | None
    results: tuple[tuple[tuple, ...], ...]
    shapes: tuple[Hashable, ...]
    single: bool  # the step returns one item, not a tuple


@dataclass(frozen=True)
class Call:
    """One use of a kernel: its arguments (expressions of the trace: a matrix, one column
    per repetition, for a mapped argument, else a vector) and the fresh symbols that stand
    for its results (one column per repetition) until compose binds them."""

    kernel: ca.Function
    columns: int  # the repetitions of a mapped step; 0 for a step called once
    mapped: tuple[bool, ...]  # per argument
    arguments: tuple[ca.SX, ...]
    results: tuple[ca.SX, ...]


class Calls:
    """The kernels traced and the calls made while recording, for one package: a kernel
    is traced once and shared by every function that calls it."""

    def __init__(self, prefix: str) -> None:
        self.prefix = prefix
        self.kernels: dict[Hashable, Kernel] = {}
        self.calls: list[Call] = []
        self._owner: dict[int, int] = {}  # a result symbol's element hash → its call
        self._made: dict[Hashable, int] = {}  # a kernel and its arguments' expressions → the call

    def call(self, step: Callable, args: tuple, mapped: int):
        """``step(*args)``; with ``mapped`` > 0 the first ``mapped`` arguments are matrices
        and each column of the results is ``step`` of those columns and the other arguments."""
        n = args[0].shape[1] if mapped else 1
        columns, shapes, classes = [], [], []
        for g, arg in enumerate(args):
            if g < mapped:
                leaves = [_leaves(arg[:, j]) for j in range(n)]
                shapes.append(("SX", (arg.shape[0], 1)))
                classes.append(tuple(_common(entries) for entries in zip(*leaves)) if leaves else ())
            else:
                flat: list[ca.SX] = []
                shapes.append(_flatten(arg, flat))
                leaves = [flat] * n
                classes.append(tuple(_class(e) for e in flat))
            columns.append(leaves)
        classes = _repeats(columns, classes, mapped)
        # Inlined: a step with a number in some columns only, and one of constants and at most
        # one symbol (a leaf body's inertia and ``one``): traced in place, the straight-line
        # code's CSE shares what equal constants give (a left and a right body of equal mass).
        if any(MIXED in group for group in classes) or sum(c == ARGUMENT for group in classes for c in group) <= 1:
            return _inline(step, args, mapped)
        key = (step.__module__, step.__qualname__, mapped, tuple(shapes), tuple(classes))
        kernel = self.kernels.get(key)
        if kernel is None:
            kernel = self._trace(step, shapes, classes, mapped)
            self.kernels[key] = kernel
        taken = [[[e for e, c in zip(col, classes[g]) if c == ARGUMENT] for col in columns[g]]
                 for g in range(len(args))]

        results = tuple(ca.SX.sym(f"r{len(self.calls)}_{o}", kernel.function.nnz_out(o) if kernel.function else 0, n)
                        for o in range(len(kernel.shapes)))
        if kernel.function is not None:
            arguments = tuple(ca.SX(ca.horzcat(*[ca.SX(ca.vertcat(*col)) for col in taken[g]])) if g < mapped
                              else ca.SX(ca.vertcat(*taken[g][0])) for g in range(len(args)))
            # The same kernel on the same expressions (a left and a right leaf body of equal
            # inertia) is called once, as the straight-line code's CSE computes it once.
            same = (kernel.function.name(), n, tuple(e.element_hash() for a in arguments for e in ca.vertsplit(ca.vec(a))))
            if same in self._made:
                results = self.calls[self._made[same]].results
            else:
                self._made[same] = len(self.calls)
                self._record(Call(kernel.function, n if mapped else 0, tuple(g < mapped for g in range(len(args))),
                                  arguments, results))
        items = []
        for r, shape in enumerate(kernel.shapes):
            values = [_rebuild(shape, iter([results[r][i, j] if kind == "out" else ca.SX(i)
                                            for kind, i in kernel.results[r]])) for j in range(n)]
            items.append(ca.horzcat(*values) if mapped else values[0])
        return items[0] if kernel.single else tuple(items)

    def _record(self, call: Call) -> None:
        index = len(self.calls)
        self.calls.append(call)
        for result in call.results:
            for i in range(result.numel()):
                self._owner[result[i].element_hash()] = index

    def _trace(self, step: Callable, shapes: list, classes: list, mapped: int) -> Kernel:
        symbols = [ca.SX.sym(f"x{g}", sum(c == ARGUMENT for c in group)) for g, group in enumerate(classes)]
        entries: list[list[ca.SX]] = []
        for g, group in enumerate(classes):
            taken = iter(range(symbols[g].numel()))
            entries.append([])
            for c in group:
                if c == ARGUMENT:
                    entries[g].append(symbols[g][next(taken)])
                elif isinstance(c, tuple):  # the same expression as an earlier shared entry
                    entries[g].append(entries[c[1]][c[2]])
                else:
                    entries[g].append(ca.SX(c))
        args = [ca.vertcat(*entries[g]) if g < mapped else _rebuild(shape, iter(entries[g]))
                for g, shape in enumerate(shapes)]
        result = step(*args)
        single = not isinstance(result, tuple)
        results, item_shapes, outputs = [], [], []
        for item in ((result,) if single else result):
            leaves: list[ca.SX] = []
            item_shapes.append(_flatten(item, leaves))
            sources, computed = [], []
            for e in leaves:
                if e.is_constant():
                    sources.append(("const", float(ca.evalf(e))))
                else:  # an argument passed through too, so that a result is whole where it lies
                    sources.append(("out", len(computed)))
                    computed.append(e)
            results.append(tuple(sources))
            outputs.append(ca.vertcat(*computed) if computed else ca.SX(0, 1))
        function = None
        if any(o.numel() for o in outputs):
            name = f"{self.prefix}{len(self.kernels)}_{step.__name__.strip('_')}"
            function = ca.Function(name, symbols, outputs, [f"x{g}" for g in range(len(symbols))],
                                   [f"y{o}" for o in range(len(outputs))], {"cse": True})
        return Kernel(function, tuple(results), tuple(item_shapes), single)

    def needed(self, expressions: list[ca.SX]) -> list[int]:
        """The calls whose results ``expressions`` read, directly or through other calls,
        in the order they were made."""
        seen: set[int] = set()
        frontier = list(expressions)
        while frontier:
            found = {self._owner[v.element_hash()] for e in frontier for v in ca.symvar(e)
                     if v.element_hash() in self._owner} - seen
            seen |= found
            frontier = [a for c in found for a in self.calls[c].arguments]
        return sorted(seen)


def _inline(step: Callable, args: tuple, mapped: int):
    """The step traced in place (each column, for a mapped step)."""
    if not mapped:
        return step(*args)
    columns = [step(*[a[:, j] for a in args[:mapped]], *args[mapped:]) for j in range(args[0].shape[1])]
    if columns and isinstance(columns[0], tuple):
        return tuple(ca.horzcat(*items) for items in zip(*columns))
    return ca.horzcat(*columns)


def _repeats(columns: list, classes: list, mapped: int) -> list[tuple]:
    """The shared arguments' classes, with an entry that is the same expression as an
    earlier shared one (a symmetric matrix's mirrored entries, a value passed twice) marked
    ``("same", group, index)``: the kernel reads it once, so products of it that the
    straight-line code's CSE shares are shared inside the kernel too."""
    first: dict[int, tuple[int, int]] = {}
    marked = list(classes)
    for g in range(mapped, len(classes)):
        group = list(classes[g])
        for i, (e, c) in enumerate(zip(columns[g][0], classes[g])):
            if c != ARGUMENT:
                continue
            h = e.element_hash()
            if h in first:
                group[i] = ("same", *first[h])
            else:
                first[h] = (g, i)
        marked[g] = tuple(group)
    return marked


def _leaves(value: ca.SX) -> list[ca.SX]:
    leaves: list[ca.SX] = []
    _flatten(value, leaves)
    return leaves


def _common(entries: tuple[ca.SX, ...]):
    """A mapped step's entry: folded where every column has the same number there, an
    argument where none has a number, MIXED otherwise (the step is then inlined)."""
    classes = {_class(e) for e in entries}
    return classes.pop() if len(classes) == 1 else MIXED


_RECORDING: ContextVar[Calls | None] = ContextVar("osc_codegen_calls", default=None)


@contextmanager
def recording(calls: Calls | None) -> Iterator[Calls | None]:
    """Trace with every :func:`kernel` step recorded in ``calls`` instead of inlined (None:
    inlined)."""
    token = _RECORDING.set(calls)
    try:
        yield calls
    finally:
        _RECORDING.reset(token)


def kernel(step: Callable) -> Callable:
    """Mark ``step`` (a pure function of SX matrices, spatial structures and static ints,
    returning an SX matrix or a tuple of them) as a kernel: inlined as it is, unless a
    :class:`Calls` is recording."""

    @functools.wraps(step)
    def marked(*args):
        calls = _RECORDING.get()
        return step(*args) if calls is None else calls.call(step, args, 0)

    return marked


def column_kernel(mapped: int = 1) -> Callable[[Callable], Callable]:
    """Mark ``step(c_1, …, c_mapped, *shared)`` (column vectors in, a column vector or a
    tuple of them out) as a kernel applied to each column of its first ``mapped``
    arguments: ``marked(C_1, …, *shared)`` is the matrix of the results (a tuple of
    matrices), a loop over the columns while a :class:`Calls` records."""

    def mark(step: Callable) -> Callable:
        @functools.wraps(step)
        def marked(*args):
            calls = _RECORDING.get()
            return _inline(step, args, mapped) if calls is None else calls.call(step, args, mapped)

        return marked

    return mark


def _class(e: ca.SX):
    """An entry's number, folded into the kernel, or ARGUMENT."""
    return float(ca.evalf(e)) if e.is_constant() else ARGUMENT


def _flatten(value, leaves: list) -> Hashable:
    """``value``'s shape (a hashable key; static values in it) and its SX entries,
    appended to ``leaves`` (column-major, structural zeros as zeros)."""
    if isinstance(value, (ca.SX, ca.DM)):
        dense = ca.densify(ca.SX(value))
        leaves.extend(dense[k] for k in range(dense.numel()))
        return ("SX", value.shape)
    if is_dataclass(value):
        return (type(value), tuple((f.name, _flatten(getattr(value, f.name), leaves)) for f in fields(value)))
    if isinstance(value, (tuple, list)):
        return (type(value), tuple(_flatten(v, leaves) for v in value))
    if isinstance(value, float):  # a number in a structure's SX slot: an entry like any other
        leaves.append(ca.SX(value))
        return ("SX", None)
    if value is None or isinstance(value, (int, str, bool)):
        return ("static", value)
    raise TypeError(f"a kernel's argument cannot be {type(value).__name__}")


def _rebuild(shape: Hashable, entries: Iterator[ca.SX]):
    kind, detail = shape[0], shape[1]
    if kind == "SX":
        if detail is None:
            return next(entries)
        rows, cols = detail
        values = [next(entries) for _ in range(rows * cols)]
        return ca.reshape(ca.vertcat(*values), rows, cols) if values else ca.SX(rows, cols)
    if kind == "static":
        return detail
    if kind in (tuple, list):
        return kind(_rebuild(s, entries) for s in detail)
    return kind(**{name: _rebuild(s, entries) for name, s in detail})


@dataclass(frozen=True)
class Scheduled:
    """A call as compact_c.py writes it: the kernel, its repetitions (0: once), which of
    its arguments are mapped, and where its arguments are outputs (and its results inputs)
    of CompactFunction.whole."""

    kernel: ca.Function
    columns: int
    mapped: tuple[bool, ...]
    arguments: tuple[int, ...]
    results: tuple[int, ...]


@dataclass(frozen=True)
class CompactFunction:
    """A function with its steps called, as compact_c.py writes it: ``whole`` maps the
    function's inputs and then the calls' results to the function's outputs and then the
    calls' arguments; its instructions run stage by stage (``stage_of``), call c right
    after stage ``after[c]``."""

    whole: ca.Function
    n_in: int
    n_out: int
    stage_of: tuple[int, ...]
    calls: tuple[Scheduled, ...]
    after: tuple[int, ...]

    @functools.cached_property
    def order(self) -> list[int]:
        """The instructions in the order they run."""
        return sorted(range(len(self.stage_of)), key=lambda k: (self.stage_of[k], k))


def compose(name: str, inputs: list[ca.SX], outputs: list[ca.SX], input_names: list[str],
            output_names: list[str], calls: Calls) -> tuple[ca.Function, CompactFunction | None]:
    """The function ``inputs → outputs`` of a recorded trace as one SX function (its calls
    expanded: the straight-line form of the same operations), and its compact form (None
    where no output reads a call)."""
    needed = calls.needed(outputs)
    if not needed:
        return ca.Function(name, inputs, outputs, input_names, output_names, {"cse": True}), None
    made = [calls.calls[c] for c in needed]
    scheduled, first_in, first_out = [], len(inputs), len(outputs)
    for c in made:
        scheduled.append(Scheduled(c.kernel, c.columns, c.mapped,
                                   tuple(range(first_out, first_out + len(c.arguments))),
                                   tuple(range(first_in, first_in + len(c.results)))))
        first_in += len(c.results)
        first_out += len(c.arguments)
    whole = ca.Function(name, [*inputs, *[r for c in made for r in c.results]],
                        [*outputs, *[ca.densify(a) for c in made for a in c.arguments]],
                        [*input_names, *[f"r{c}_{o}" for c, call in zip(needed, made) for o in range(len(call.results))]],
                        [*output_names, *[f"x{c}_{g}" for c, call in zip(needed, made) for g in range(len(call.arguments))]],
                        {"cse": True})
    stage_of, after = _levels(whole, scheduled, len(inputs), len(outputs))
    code = CompactFunction(whole, len(inputs), len(outputs), tuple(stage_of), tuple(scheduled), tuple(after))
    return _expanded(code, name, inputs, input_names, output_names), code


def _expanded(code: CompactFunction, name: str, inputs: list[ca.SX], input_names: list[str],
              output_names: list[str]) -> ca.Function:
    """The compact function's operations, in the order it runs them, as one SX function:
    each kernel's instructions inlined where it is called."""
    f = code.whole
    ops = [f.instruction_id(k) for k in range(f.n_instructions())]
    sources = instruction_sources(f, ops)
    value: dict[int, ca.SX] = {}
    bound: dict[int, ca.SX] = {}  # the calls' results, by input of ``whole``
    outputs = [[ca.SX(0.0)] * f.nnz_out(i) for i in range(f.n_out())]
    done = -1  # the last stage whose calls have run
    for k in code.order:
        while done < code.stage_of[k]:
            for c in (c for c, after in enumerate(code.after) if after == done):
                call = code.calls[c]
                args = [ca.reshape(ca.vertcat(*outputs[o]), f.size_out(o)) for o in call.arguments]
                bound.update(zip(call.results, run(call, args)))
            done += 1
        op = ops[k]
        if op == ca.OP_INPUT:
            i, nz = f.instruction_input(k)
            value[k] = inputs[i].nz[nz] if i < code.n_in else bound[i].nz[nz]
        elif op == ca.OP_CONST:
            value[k] = ca.SX(f.instruction_constant(k))
        elif op == ca.OP_OUTPUT:
            i, nz = f.instruction_output(k)
            outputs[i][nz] = value[sources[k][0]]
        else:
            args = [value[v] for v in sources[k]]
            value[k] = ca.SX.binary(op, *args) if len(args) == 2 else ca.SX.unary(op, args[0])
    final = [ca.SX(f.sparsity_out(i), ca.vertcat(*outputs[i])) for i in range(code.n_out)]
    return ca.Function(name, inputs, final, input_names, output_names)


def run(call: Scheduled, args: list[ca.SX]) -> list[ca.SX]:
    """A call's results on symbolic arguments: its kernel's instructions, column by column."""
    if not call.columns:
        return call.kernel.call(args)
    columns = [call.kernel.call([a[:, j] if m else a for a, m in zip(args, call.mapped)]) for j in range(call.columns)]
    return [ca.horzcat(*items) for items in zip(*columns)]


def _levels(function: ca.Function, calls: list[Scheduled], n_in: int, n_out: int) -> tuple[list[int], list[int]]:
    """Each instruction's stage: the number of calls on its longest path from the inputs;
    and the stage after which each call runs (the last its arguments need)."""
    ops = [function.instruction_id(k) for k in range(function.n_instructions())]
    reads = [[] if op == ca.OP_INPUT else function.instruction_input(k) for k, op in enumerate(ops)]
    read_from = [function.instruction_input(k)[0] if op == ca.OP_INPUT else -1 for k, op in enumerate(ops)]
    written = [function.instruction_output(k)[0] for k in range(len(ops))]  # a slot, or an output's index
    reader = {i: c for c, call in enumerate(calls) for i in call.results}  # an input → the call it is a result of
    writer = {o: c for c, call in enumerate(calls) for o in call.arguments}  # an output → the call it is an argument of
    after = [0] * len(calls)
    while True:
        level, slot_level, needs = [0] * len(ops), {}, [0] * len(calls)
        for k, op in enumerate(ops):
            if op == ca.OP_INPUT:
                i = read_from[k]
                level[k] = after[reader[i]] + 1 if i >= n_in else 0
            elif op != ca.OP_CONST:
                level[k] = max((slot_level[s] for s in reads[k]), default=0)
            if op == ca.OP_OUTPUT:
                o = written[k]
                if o >= n_out:
                    needs[writer[o]] = max(needs[writer[o]], level[k])
            else:
                slot_level[written[k]] = level[k]
        if needs == after:
            break
        after = needs
    last = max(level, default=0)
    return [last if op == ca.OP_OUTPUT and written[k] < n_out else level[k] for k, op in enumerate(ops)], after


class Flattened:
    """A compact function's operations exactly as its C runs them, written out: every
    statement of its stages and, where each call is made, its kernel's instructions once
    per column, as one instruction list with the interface of an SX function's
    (``instruction_id``, ``instruction_input``, ``instruction_output``,
    ``instruction_constant``), work slots reused after their last reader. The batch twins
    (lanes.py) replay it, so each lane's numbers are bitwise the compact function's; an SX
    function of the same operations would not do: CasADi simplifies as it builds (``(x + y)
    − y`` is ``x``) where a call's arguments meet its kernel's instructions."""

    def __init__(self, code: CompactFunction, reference: ca.Function) -> None:
        self._reference = reference  # the expanded SX function: names and sizes of inputs and outputs
        self._rows: list[tuple[int, tuple, tuple, float]] = []  # (opcode, inputs, outputs, constant)
        values = _flattened_values(code)
        self._assign_slots(values)

    # The interface lanes.py and split.py read.
    def is_a(self, kind: str) -> bool:
        return kind == "SXFunction"

    def class_name(self) -> str:
        return "SXFunction"

    def name(self) -> str:
        return self._reference.name()

    def n_instructions(self) -> int:
        return len(self._rows)

    def instruction_id(self, k: int) -> int:
        return self._rows[k][0]

    def instruction_input(self, k: int) -> list[int]:
        return list(self._rows[k][1])

    def instruction_output(self, k: int) -> list[int]:
        return list(self._rows[k][2])

    def instruction_constant(self, k: int) -> float:
        return self._rows[k][3]

    def __getattr__(self, attribute: str):
        # n_in, name_in, nnz_in, numel_in, n_out, name_out, nnz_out, numel_out, sparsity_*, ...
        return getattr(self._reference, attribute)

    def _assign_slots(self, values: list[tuple[int, tuple, tuple, float]]) -> None:
        """``values``: (opcode, source value ids, (output, nz) for OUTPUT or (input, nz) for
        INPUT, constant), each row's value id its index. Slots: lowest free after last read."""
        last: dict[int, int] = {}
        for k, (_, sources, _, _) in enumerate(values):
            for v in sources:
                last[v] = k
        slot: dict[int, int] = {}
        free: list[int] = []
        count = 0
        for k, (op, sources, where, constant) in enumerate(values):
            reads = tuple(slot[v] for v in sources)
            for v in set(sources):
                if last[v] == k:
                    heapq.heappush(free, slot[v])
            if op == ca.OP_OUTPUT:
                self._rows.append((op, reads, where, 0.0))
                continue
            if k not in last:
                continue  # nothing reads it
            if free:
                slot[k] = heapq.heappop(free)
            else:
                slot[k], count = count, count + 1
            self._rows.append((op, where if op == ca.OP_INPUT else reads, (slot[k],), constant))


def _flattened_values(code: CompactFunction) -> list[tuple[int, tuple, tuple, float]]:
    """The rows of :class:`Flattened`, each value identified by its row."""
    f = code.whole
    ops = [f.instruction_id(k) for k in range(f.n_instructions())]
    sources = instruction_sources(f, ops)
    rows: list[tuple[int, tuple, tuple, float]] = []
    value: dict[int, int] = {}  # an instruction of ``whole`` → its row
    argument: dict[tuple[int, int], int] = {}  # (output of ``whole``, nz) → the row it copies
    result: dict[tuple[int, int], int] = {}  # (input of ``whole``, nz) → the row that computed it
    positions = {}
    for c, at in enumerate(call_positions(code)):
        positions.setdefault(at, []).append(c)
    order = code.order
    for p in range(len(order) + 1):
        for c in positions.get(p, []):
            _flatten_call(code, code.calls[c], rows, argument, result)
        if p == len(order):
            break
        k = order[p]
        op = ops[k]
        if op == ca.OP_INPUT:
            i, nz = f.instruction_input(k)
            if i < code.n_in:
                rows.append((op, (), (i, nz), 0.0))
                value[k] = len(rows) - 1
            else:
                value[k] = result[(i, nz)]
        elif op == ca.OP_CONST:
            rows.append((op, (), (), f.instruction_constant(k)))
            value[k] = len(rows) - 1
        elif op == ca.OP_OUTPUT:
            o, nz = f.instruction_output(k)
            if o < code.n_out:
                rows.append((op, (value[sources[k][0]],), (o, nz), 0.0))
            else:
                argument[(o, nz)] = value[sources[k][0]]
        else:
            rows.append((op, tuple(value[v] for v in sources[k]), (), 0.0))
            value[k] = len(rows) - 1
    return rows


@functools.lru_cache(maxsize=None)
def _instructions(kernel: ca.Function) -> tuple[list[int], list[list[int]], list, list, list]:
    """A kernel's opcodes, sources, inputs, outputs and constants, read once."""
    n = kernel.n_instructions()
    ops = [kernel.instruction_id(k) for k in range(n)]
    inputs = [kernel.instruction_input(k) if op == ca.OP_INPUT else None for k, op in enumerate(ops)]
    outputs = [kernel.instruction_output(k) if op == ca.OP_OUTPUT else None for k, op in enumerate(ops)]
    constants = [kernel.instruction_constant(k) if op == ca.OP_CONST else None for k, op in enumerate(ops)]
    return ops, instruction_sources(kernel, ops), inputs, outputs, constants


def _flatten_call(code: CompactFunction, call: Scheduled, rows: list, argument: dict, result: dict) -> None:
    """A call's kernel instructions, once per column, reading its arguments' rows."""
    ops, sources, inputs, outputs, constants = _instructions(call.kernel)
    f = code.whole
    for j in range(max(1, call.columns)):
        value: dict[int, int] = {}
        for k, op in enumerate(ops):
            if op == ca.OP_INPUT:
                g, nz = inputs[k]
                o = call.arguments[g]
                offset = j * f.size_out(o)[0] if call.mapped[g] else 0
                value[k] = argument[(o, offset + nz)]
            elif op == ca.OP_CONST:
                rows.append((op, (), (), constants[k]))
                value[k] = len(rows) - 1
            elif op == ca.OP_OUTPUT:
                r, nz = outputs[k]
                i = call.results[r]
                result[(i, j * f.size_in(i)[0] + nz)] = value[sources[k][0]]
            else:
                rows.append((op, tuple(value[v] for v in sources[k]), (), 0.0))
                value[k] = len(rows) - 1


def call_positions(code: CompactFunction) -> list[int]:
    """Each call's place in the order: before the first instruction of the stages after its own."""
    order = code.order
    first: dict[int, int] = {}  # a stage → the position of its first instruction
    for p, k in enumerate(order):
        first.setdefault(code.stage_of[k], p)
    stages = sorted(first)  # in order, so their first positions rise too
    positions = [first[stage] for stage in stages] + [len(order)]
    return [positions[bisect.bisect_right(stages, after)] for after in code.after]
