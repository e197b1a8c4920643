"""Stage 3: the generated functions, their names, arguments and CasADi graphs.

One fixed list (:data:`FUNCTIONS`) says what each public C function takes and
returns; the manifest, the header and the verification are all derived from
it. :func:`build_functions` traces the recursions once for a chain and wraps
each public function's outputs into a :class:`casadi.Function`.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from . import recursions as rec
from .model import Chain, ModelError

#: The task axes in their fixed order, ``[linear; angular]``.
TASK_AXES = ("x", "y", "z", "rx", "ry", "rz")
#: Named subsets a user can give instead of a list.
TASK_ALIASES = {"all": TASK_AXES, "position": ("x", "y", "z"), "orientation": ("rx", "ry", "rz")}

#: Extra outputs of every function that factors Ω: its pivots and its diagonal,
#: read by the C wrapper to decide the return code.
FACTOR_OUTPUTS = ("pivots", "omega_diag")


@dataclass(frozen=True)
class Argument:
    """One argument of a C function: its name and its size in terms of the robot."""

    name: str
    size: str  # "nq", "nv", "task_dim", "task_dim^2", or "scalar" (passed by value)
    doc: str  # ASCII: it goes into the generated C


#: How a function's C wrapper decides its return code.
#: ``none``: always 0. ``factor``: Ω's Cholesky pivots against the relative threshold.
#: ``damped``: ``damping`` must be finite and > 0; the pivots then only need to be finite.
CHECKS = ("none", "factor", "damped")


@dataclass(frozen=True)
class FunctionSpec:
    """A public C function ``NAME_<key>``."""

    key: str
    inputs: tuple[Argument, ...]
    outputs: tuple[Argument, ...]
    check: str  # one of CHECKS
    summary: str  # ASCII: it goes into the generated C
    equations: str

    @property
    def factored(self) -> bool:
        """It factors Ω, so CasADi also returns the pivots and Ω's diagonal."""
        return self.check != "none"


_Q = Argument("q", "nq", "joint coordinates [rad, m], base to tip")
_QD = Argument("qd", "nv", "joint velocities [rad/s, m/s]")
_F = Argument("f", "task_dim", "tip force [force; moment] in the task frame [N, N m]")
_DAMPING = Argument("damping", "scalar", "added to Omega's diagonal before inverting; finite, > 0")
_LAMBDA = Argument("lambda", "task_dim^2", "operational-space inertia, column-major")
_LAMBDA_DAMPED = Argument("lambda", "task_dim^2", "(Omega + damping 1)^-1, column-major")
_OMEGA = Argument("omega", "task_dim^2", "operational-space compliance J M^-1 J^T, column-major")
_MU = Argument("mu", "task_dim", "Coriolis/centrifugal force (the paper's c(0))")
_P = Argument("p", "task_dim", "gravity force (the paper's g(0))")
_TAU = Argument("tau", "nv", "joint torques [N m] (forces [N] for prismatic joints)")

FUNCTIONS: tuple[FunctionSpec, ...] = (
    FunctionSpec("lambda", (_Q,), (_LAMBDA,), "factor",
                 "Lambda(q) = (J M^-1 J^T)^-1, the operational-space inertia", "eqs. 37, 58, 12"),
    FunctionSpec("coriolis", (_Q, _QD), (_MU,), "factor",
                 "mu(q, qd) = Lambda (J M^-1 C qd - Jdot qd), the Coriolis/centrifugal force",
                 "eqs. 37, 58, 62-72, 65"),
    FunctionSpec("gravity", (_Q,), (_P,), "factor",
                 "p(q) = Lambda J M^-1 g, the gravity force", "eqs. 37, 58, 69-72, 65"),
    FunctionSpec("jtf", (_Q, _F), (_TAU,), "none",
                 "tau = J^T f, the joint torques that produce a tip force", "eq. 39"),
    FunctionSpec("dynamics", (_Q, _QD), (_LAMBDA, _MU, _P), "factor",
                 "Lambda, mu and p at once, sharing the sweeps and the factor",
                 "eqs. 37, 58, 62-72, 12, 65"),
    FunctionSpec("omega", (_Q,), (_OMEGA,), "none",
                 "Omega(q) = J M^-1 J^T, the operational-space compliance (defined at every pose)",
                 "eqs. 37, 58, 60-61"),
    FunctionSpec("lambda_damped", (_Q, _DAMPING), (_LAMBDA_DAMPED,), "damped",
                 "(Omega + damping 1)^-1: a damped Lambda, finite through singular poses",
                 "eqs. 37, 58, 12"),
    FunctionSpec("dynamics_damped", (_Q, _QD, _DAMPING), (_LAMBDA_DAMPED, _MU, _P), "damped",
                 "Lambda, mu and p with (Omega + damping 1) in place of Omega",
                 "eqs. 37, 58, 62-72, 12, 65"),
)


@dataclass(frozen=True)
class GenerationOptions:
    """Choices that change the generated code."""

    frame: str = "world"  # "world" (LOCAL_WORLD_ALIGNED) or "local" (LOCAL)
    pivot_threshold: float = 1e-12  # relative to the largest diagonal entry of Ω
    real: str = "double"  # the C type of every number: "double" or "float"
    task: tuple[str, ...] = TASK_AXES  # the task axes, a subset of TASK_AXES in its order

    @property
    def task_dim(self) -> int:
        return len(self.task)

    @property
    def task_indices(self) -> list[int]:
        return [TASK_AXES.index(axis) for axis in self.task]


def parse_task(text: str) -> tuple[str, ...]:
    """``x,y,z`` (any subset of TASK_AXES, put in its order), or ``position``, ``orientation``, ``all``."""
    if text in TASK_ALIASES:
        return TASK_ALIASES[text]
    axes = [a.strip() for a in text.split(",") if a.strip()]
    unknown = [a for a in axes if a not in TASK_AXES]
    if unknown or not axes:
        raise ModelError(f"--task '{text}': axes are {', '.join(TASK_AXES)} (or {', '.join(TASK_ALIASES)})")
    if len(set(axes)) != len(axes):
        raise ModelError(f"--task '{text}' names an axis twice")
    return tuple(a for a in TASK_AXES if a in axes)


@dataclass(frozen=True)
class BuiltFunction:
    spec: FunctionSpec
    function: ca.Function
    ops: int
    variant: str  # the transform variant traced (see recursions.TRANSFORM_VARIANTS)


def argument_size(arg: Argument, n: int, task_dim: int) -> int:
    sizes = {"nq": n, "nv": n, "task_dim": task_dim, "task_dim^2": task_dim * task_dim, "scalar": 1}
    return sizes[arg.size]


def build_functions(chain: Chain, options: GenerationOptions, prefix: str) -> tuple[BuiltFunction, ...]:
    """Trace the recursions for ``chain`` and build one CasADi function per public function.

    Every transform variant is traced; the one with the fewest operations in all is kept."""
    if options.frame not in rec.TASK_FRAMES:
        raise ValueError(f"unknown task frame '{options.frame}' (choose from {', '.join(rec.TASK_FRAMES)})")
    n = chain.n
    m = options.task_dim
    if n < m:
        raise ModelError(
            f"the chain to '{chain.tip}' has {n} moving joints: a {m}-D task needs at least {m} "
            f"(choose fewer task axes with --task, e.g. --task position)"
        )
    check_joint_inertias(chain)
    symbols = {"q": ca.SX.sym("q", n), "qd": ca.SX.sym("qd", n), "f": ca.SX.sym("f", m),
               "damping": ca.SX.sym("damping"), "one": ca.SX.sym("one")}
    candidates = [_build(chain, options, prefix, symbols, variant) for variant in rec.TRANSFORM_VARIANTS]
    return min(candidates, key=lambda built: sum(b.ops for b in built))


def _build(chain: Chain, options: GenerationOptions, prefix: str, symbols: dict[str, ca.SX],
           variant: str) -> tuple[BuiltFunction, ...]:
    # CasADi prints a reciprocal as `1./x`, a double literal, so in a float build C would
    # divide in double precision. There the numerator is a float input that the C wrapper
    # sets to 1, and every operation stays in single precision.
    one = symbols["one"] if options.real == "float" else 1.0
    traced = _trace(chain, options, symbols, variant, one)
    built = []
    for spec in FUNCTIONS:
        results = traced[spec.check == "damped"]
        outputs = [results[a.name] for a in spec.outputs]
        names = [a.name for a in spec.outputs]
        if spec.factored:
            outputs += [results[name] for name in FACTOR_OUTPUTS]
            names += list(FACTOR_OUTPUTS)
        inputs = [a.name for a in spec.inputs] + (["one"] if options.real == "float" else [])
        function = ca.Function(
            casadi_name(prefix, spec.key),
            [symbols[name] for name in inputs],
            outputs,
            inputs,
            names,
            {"cse": True},
        )
        built.append(BuiltFunction(spec, function, count_operations(function), variant))
    return tuple(built)


def _trace(chain: Chain, options: GenerationOptions, symbols: dict[str, ca.SX], variant: str,
           one=1.0) -> dict[bool, dict[str, ca.SX]]:
    """Every output expression, traced once (common subexpressions are shared);
    ``[False]`` with Ω itself, ``[True]`` with ``Ω + damping·1``. ``one`` is the
    numerator of every reciprocal: 1, or in a float build the input ``one``.

    A task subspace keeps the selected rows of the task-frame quantities: Ω is the
    selected block of the full Ω (so Λ is its inverse, not a block of the full Λ),
    ``μ = −Λ S β̇``, and ``f`` fills the selected entries of the tip force."""
    q, qd, frame = symbols["q"], symbols["qd"], options.frame
    rows, m = options.task_indices, options.task_dim
    kin = rec.link_transforms(chain, q, variant)
    R_tip = rec.tip_rotation(kin) if frame == "world" else None
    art = rec.articulated_inertias(chain, kin, one)
    omega = rec.task_compliance(rec.compliance_sweep(chain, kin, art), frame, R_tip)[rows, rows]
    velocity_part = rec.task_acceleration(rec.free_tip_acceleration(chain, kin, art, qd, gravity=False), frame, R_tip)
    gravity_part = rec.task_acceleration(rec.free_tip_acceleration(chain, kin, art, None, gravity=True), frame, R_tip)
    force = ca.SX.zeros(len(TASK_AXES))
    for k, row in enumerate(rows):
        force[row] = symbols["f"][k]
    tau = rec.joint_torques(chain, kin, force, frame, R_tip)
    damping = symbols["damping"]
    traced = {}
    for damped in (False, True):
        factor = rec.cholesky(omega + damping * ca.SX.eye(m), min_pivot=damping, one=one) if damped \
            else rec.cholesky(omega, one=one)
        traced[damped] = {
            "lambda": ca.reshape(rec.inverse(factor), m * m, 1),
            "omega": ca.reshape(omega, m * m, 1),
            "mu": -rec.solve(factor, velocity_part[rows]),
            "p": -rec.solve(factor, gravity_part[rows]),
            "tau": tau,
            "pivots": factor.pivots,
            "omega_diag": ca.diag(omega),
        }
    return traced


def casadi_name(prefix: str, key: str) -> str:
    """CasADi's name for a function: a letter first, no consecutive underscores (CasADi's
    rule, stricter than C's). It is static in the generated C, so only needs to be unique there."""
    words = [w for w in prefix.split("_") if w]
    return "_".join(["osc", *words, key])


def check_joint_inertias(chain: Chain, samples: int = 8) -> None:
    """Refuse a joint whose ``D_i = S_iᵀ I^A_i S_i`` (eq. 37) is zero or negative: its body
    and everything it carries have no inertia about its axis, so M is singular.
    ``D_i`` depends on q; it is evaluated at q = 0 and at ``samples`` seeded random poses."""
    import numpy as np

    q = ca.SX.sym("q", chain.n)
    D = ca.Function("D", [q], [ca.vertcat(*rec.articulated_inertias(chain, rec.link_transforms(chain, q)).D)])
    rng = np.random.default_rng(0)
    lo = np.array([max(link.lower, -np.pi) for link in chain.links])
    hi = np.array([min(link.upper, np.pi) for link in chain.links])
    for sample in [np.zeros(chain.n)] + [rng.uniform(lo, hi) for _ in range(samples)]:
        values = np.array(D(sample)).ravel()
        scale = max(float(np.nanmax(np.abs(values))), 1e-300)
        for link, value in zip(chain.links, values):
            if not value > 1e-12 * scale:
                raise ModelError(
                    f"joint '{link.joint}': D = S^T I^A S is {value:.3g} at q = {np.round(sample, 3).tolist()}: "
                    "the bodies it moves have no inertia about its axis, so the mass matrix is singular"
                )


def count_operations(function: ca.Function) -> int:
    """Arithmetic operations: CasADi instructions other than inputs, outputs and constants."""
    skip = {ca.OP_INPUT, ca.OP_OUTPUT, ca.OP_CONST, ca.OP_PARAMETER}
    return sum(1 for k in range(function.n_instructions()) if function.instruction_id(k) not in skip)
