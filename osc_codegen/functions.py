"""Stage 3: one CasADi function per catalogue entry.

:func:`build_functions` traces the recursions once for a chain (taskspace.py) and
wraps each chosen catalogue entry's outputs (catalog.py) into a
:class:`casadi.Function`, in the internal frames where it costs least.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import casadi as ca

from . import operations
from .catalog import BASE_DOFS, COMPACT_OPERATIONS, FunctionSpec, GenerationOptions, casadi_name
from .compact import Calls, CompactFunction, Flattened, compose, recording
from .errors import ModelError
from .frames import reframe
from .model import Chain
from .model_checks import check_dynamics, fitting_axes, suggested_tasks
from .split import split_function
from .taskspace import trace


@dataclass(frozen=True)
class BuiltFunction:
    spec: FunctionSpec
    function: ca.Function
    ops: int
    framing: str = "urdf"  # the internal frames traced: "urdf" (as the file lays them out) or "dh" (frames.reframe)
    compliance_columns: int | None = None  # bodies eq. 58 carried as columns (None: naive, or no Ω)
    # The same operations as one SX function's instruction list: the one split.py cut into
    # stages, or the compact form's as its C runs them (compact.Flattened); None: ``function``.
    traced: "ca.Function | Flattened | None" = None
    compact: CompactFunction | None = None  # the compact form's plan (compact_c.py writes its C); None: straight

    @property
    def whole(self) -> ca.Function:
        """The function as one SX function of CasADi instructions, before any cut."""
        return self.traced if self.traced is not None else self.function


def build_functions(chain: Chain, options: GenerationOptions, prefix: str) -> tuple[BuiltFunction, ...]:
    """Trace the recursions for ``chain`` and build one CasADi function per catalogue entry
    that ``options`` select (:meth:`~osc_codegen.catalog.GenerationOptions.specs`).

    The recursions are traced in both internal frames (the URDF's, and the DH-like
    frames of :mod:`osc_codegen.frames`); each function is kept in the one where it
    has the fewest operations."""
    m = options.task_dim
    _check_task_dimensions(chain, options)
    if options.contacts and chain.base is None:
        raise ModelError("contact frames balance a floating base, and this chain has none")
    if options.algorithm == "naive" and chain.base is not None:
        raise ModelError("--algorithm naive (the baseline) has no floating base: use the recursions (the default)")
    check_dynamics(chain, options)
    symbols = {"q": ca.SX.sym("q", chain.nq), "qd": ca.SX.sym("qd", chain.nv), "f": ca.SX.sym("f", m),
               "a_des": ca.SX.sym("a_des", m), "tau0": ca.SX.sym("tau0", chain.nv),
               "payload": ca.SX.sym("payload", 10 * max(1, len(chain.tips))),
               "damping": ca.SX.sym("damping"), "one": ca.SX.sym("one"),
               "stance": ca.SX.sym("stance", options.contacts), "tau0_actuated": ca.SX.sym("tau0_actuated", max(chain.nv - BASE_DOFS, 0))}
    framings = {"urdf": chain, "dh": reframe(chain)}
    if chain.tips:  # several task frames: the URDF's (frames.reframe places one tip)
        framings = {"urdf": chain}
    elif options.framing != "auto":
        framings = {options.framing: framings[options.framing]}
    candidates = [_build(framed, options, prefix, symbols, label) for label, framed in framings.items()]
    # Each function in the frames where it costs least: they give the same numbers to rounding,
    # and one choice for the whole package left UR5's snapped `lambda` 20 operations dearer.
    cheapest = [min(versions, key=lambda built: built.ops) for versions in zip(*candidates)]
    # The compact form where the rule picks it, traced again in the same frames.
    wanted = [compact_form(b, options) for b in cheapest]
    compact = {label: _build(framings[label], options, prefix, symbols, label, compact=True)
               for label in sorted({b.framing for b, w in zip(cheapest, wanted) if w})}
    chosen = [compact[b.framing][i] if w else b for i, (b, w) in enumerate(zip(cheapest, wanted))]
    # Counted as traced; the long straight ones are then cut into stages for the compiler (split.py).
    staged = [(b, b.function if b.compact else split_function(b.function, options.stage_operations)) for b in chosen]
    return tuple(b if cut is b.function else replace(b, function=cut, traced=b.whole) for b, cut in staged)


def _check_task_dimensions(chain: Chain, options: GenerationOptions) -> None:
    """Each task frame needs at least as many coordinates moving it as it has axes, and the
    stacked task no more rows than the robot has velocities."""
    if len(options.tasks) != max(1, len(chain.tips)):
        raise ModelError(f"{max(1, len(chain.tips))} task frames but {len(options.tasks)} task axis sets")
    views = [chain.for_tip(k) for k in range(len(chain.tips))] if chain.tips else [chain]
    if options.payload and any(not view.path for view in views):
        raise ModelError(f"--payload on '{next(v.tip for v in views if not v.path)}', a frame on the floating base: "
                         "a payload there is part of the base's inertia (change the file's, or give it on a link)")
    for view, task in zip(views, options.tasks):
        n = len(view.path) + chain.v_offset  # the coordinates that move the tip
        if n < len(task):
            fits = ",".join(fitting_axes(view, options.frame)[0])
            raise ModelError(f"the chain to '{view.tip}' has {n} moving joints: a {len(task)}-D task needs at "
                             f"least {len(task)}; a task that fits: --task {fits}")
    if options.task_dim > chain.nv:
        frames = ", ".join(f"'{view.tip}'" for view in views)
        fits = suggested_tasks(chain, options.frame)
        raise ModelError(f"the task frames {frames} have {options.task_dim} rows together, more than the "
                         f"{chain.nv} velocities that move them; tasks that fit: {fits}")


def _build(chain: Chain, options: GenerationOptions, prefix: str, symbols: dict[str, ca.SX],
           framing: str = "urdf", compact: bool = False) -> tuple[BuiltFunction, ...]:
    # The numerator of every reciprocal is an input that the C wrapper sets to 1. With the
    # number 1, CasADi rewrites each product x·(1/d) as x/d: Panda's `dynamics` had 119
    # divisions for its 13 pivots. In a float build it also keeps C from dividing in double
    # precision (CasADi prints `1./x`, a double literal).
    calls = Calls(casadi_name(prefix, "k" if framing == "urdf" else f"k{framing}")) if compact else None
    with recording(calls):
        traced = trace(chain, options, symbols, symbols["one"])
    built = []
    for spec in options.specs():
        results = traced.results[spec.damping]
        # Dense: CasADi writes only the structural nonzeros of a sparse output, and a
        # structural zero (a Jacobian entry, an axis of the pose) must still be written.
        outputs = [ca.densify(results[a.traced]) for a in spec.outputs]
        names = [a.name for a in spec.outputs]
        outputs += [results[name] for name in spec.check_outputs]
        names += list(spec.check_outputs)
        inputs = [a.name for a in spec.inputs] + ["one"]
        arguments = [symbols[name] for name in inputs]
        name = casadi_name(prefix, spec.key)
        if calls is None:
            function, code = ca.Function(name, arguments, outputs, inputs, names, {"cse": True}), None
        else:
            function, code = compose(name, arguments, outputs, inputs, names, calls)
        # A compact function's operations as its C runs them (the twins replay them; counted here)
        flat = Flattened(code, function) if code is not None else None
        built.append(BuiltFunction(spec, function, operations.count_operations(flat or function), framing,
                                   traced.columns if spec.uses_compliance else None, flat, code))
    return tuple(built)


def compact_form(built: BuiltFunction, options: GenerationOptions) -> bool:
    """Whether a function takes the compact form (compact.py): always with ``--form compact``,
    never with ``--form straight``, and by default where its straight-line form has more
    than COMPACT_OPERATIONS operations (docs/generated-c.md, "The compact form")."""
    if options.form != "auto":
        return options.form == "compact"
    return built.ops > COMPACT_OPERATIONS
