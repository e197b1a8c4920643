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

TASK_DIM = 6

#: Extra outputs of every function that factors Ω: its pivots and its diagonal,
#: read by the C wrapper to decide the return code.
FACTOR_OUTPUTS = ("pivots", "omega_diag")


@dataclass(frozen=True)
class Argument:
    """One array argument of a C function: its name and its size in terms of the robot."""

    name: str
    size: str  # "nq", "nv", "task_dim" or "task_dim^2"
    doc: str


@dataclass(frozen=True)
class FunctionSpec:
    """A public C function ``NAME_<key>``."""

    key: str
    inputs: tuple[Argument, ...]
    outputs: tuple[Argument, ...]
    factored: bool  # it factors Ω, so it checks the pivots and may return non-zero
    summary: str  # ASCII: it goes into the generated C
    equations: str


_Q = Argument("q", "nq", "joint angles [rad], base to tip")
_QD = Argument("qd", "nv", "joint velocities [rad/s]")
_F = Argument("f", "task_dim", "tip force [force; moment] in the task frame [N, N m]")
_LAMBDA = Argument("lambda", "task_dim^2", "operational-space inertia, column-major")
_MU = Argument("mu", "task_dim", "Coriolis/centrifugal force (the paper's c(0))")
_P = Argument("p", "task_dim", "gravity force (the paper's g(0))")
_TAU = Argument("tau", "nv", "joint torques [N m]")

FUNCTIONS: tuple[FunctionSpec, ...] = (
    FunctionSpec("lambda", (_Q,), (_LAMBDA,), True,
                 "Lambda(q) = (J M^-1 J^T)^-1, the operational-space inertia", "eqs. 37, 58, 12"),
    FunctionSpec("coriolis", (_Q, _QD), (_MU,), True,
                 "mu(q, qd) = Lambda (J M^-1 C qd - Jdot qd), the Coriolis/centrifugal force",
                 "eqs. 37, 58, 62-72, 65"),
    FunctionSpec("gravity", (_Q,), (_P,), True,
                 "p(q) = Lambda J M^-1 g, the gravity force", "eqs. 37, 58, 69-72, 65"),
    FunctionSpec("jtf", (_Q, _F), (_TAU,), False,
                 "tau = J^T f, the joint torques that produce a tip force", "eq. 39"),
    FunctionSpec("dynamics", (_Q, _QD), (_LAMBDA, _MU, _P), True,
                 "Lambda, mu and p at once, sharing the sweeps and the factor",
                 "eqs. 37, 58, 62-72, 12, 65"),
)


@dataclass(frozen=True)
class GenerationOptions:
    """Choices that change the generated code."""

    frame: str = "world"  # "world" (LOCAL_WORLD_ALIGNED) or "local" (LOCAL)
    pivot_threshold: float = 1e-12  # relative to the largest diagonal entry of Ω


@dataclass(frozen=True)
class BuiltFunction:
    spec: FunctionSpec
    function: ca.Function
    ops: int
    variant: str  # the transform variant traced (see recursions.TRANSFORM_VARIANTS)


def argument_size(arg: Argument, chain: Chain) -> int:
    return {"nq": chain.n, "nv": chain.n, "task_dim": TASK_DIM, "task_dim^2": TASK_DIM * TASK_DIM}[arg.size]


def build_functions(chain: Chain, options: GenerationOptions, prefix: str) -> tuple[BuiltFunction, ...]:
    """Trace the recursions for ``chain`` and build one CasADi function per public function.

    Every transform variant is traced; the one with the fewest operations in all is kept."""
    if options.frame not in rec.TASK_FRAMES:
        raise ValueError(f"unknown task frame '{options.frame}' (choose from {', '.join(rec.TASK_FRAMES)})")
    n = chain.n
    if n < TASK_DIM:
        raise ModelError(
            f"the chain to '{chain.tip}' has {n} moving joints: a {TASK_DIM}-D task needs at least "
            f"{TASK_DIM} (task subspaces such as a position-only task are not supported yet)"
        )
    symbols = {"q": ca.SX.sym("q", n), "qd": ca.SX.sym("qd", n), "f": ca.SX.sym("f", TASK_DIM)}
    candidates = [_build(chain, options, prefix, symbols, variant) for variant in rec.TRANSFORM_VARIANTS]
    return min(candidates, key=lambda built: sum(b.ops for b in built))


def _build(chain: Chain, options: GenerationOptions, prefix: str, symbols: dict[str, ca.SX],
           variant: str) -> tuple[BuiltFunction, ...]:
    traced = _trace(chain, options.frame, symbols, variant)
    built = []
    for spec in FUNCTIONS:
        outputs = [traced[a.name] for a in spec.outputs]
        names = [a.name for a in spec.outputs]
        if spec.factored:
            outputs += [traced[name] for name in FACTOR_OUTPUTS]
            names += list(FACTOR_OUTPUTS)
        function = ca.Function(
            f"{prefix}_cg_{spec.key}",
            [symbols[a.name] for a in spec.inputs],
            outputs,
            [a.name for a in spec.inputs],
            names,
            {"cse": True},
        )
        built.append(BuiltFunction(spec, function, count_operations(function), variant))
    return tuple(built)


def _trace(chain: Chain, frame: str, symbols: dict[str, ca.SX], variant: str) -> dict[str, ca.SX]:
    """Every output expression, traced once (common subexpressions are shared)."""
    q, qd = symbols["q"], symbols["qd"]
    kin = rec.link_transforms(chain, q, variant)
    R_tip = rec.tip_rotation(kin) if frame == "world" else None
    art = rec.articulated_inertias(chain, kin)
    omega = rec.task_compliance(rec.compliance_sweep(chain, kin, art), frame, R_tip)
    factor = rec.cholesky(omega)
    velocity_part = rec.task_acceleration(rec.free_tip_acceleration(chain, kin, art, qd, gravity=False), frame, R_tip)
    gravity_part = rec.task_acceleration(rec.free_tip_acceleration(chain, kin, art, None, gravity=True), frame, R_tip)
    return {
        "lambda": ca.reshape(rec.inverse(factor), TASK_DIM * TASK_DIM, 1),
        "mu": -rec.solve(factor, velocity_part),
        "p": -rec.solve(factor, gravity_part),
        "tau": rec.joint_torques(chain, kin, symbols["f"], frame, R_tip),
        "pivots": factor.pivots,
        "omega_diag": ca.diag(omega),
    }


def count_operations(function: ca.Function) -> int:
    """Arithmetic operations: CasADi instructions other than inputs, outputs and constants."""
    skip = {ca.OP_INPUT, ca.OP_OUTPUT, ca.OP_CONST, ca.OP_PARAMETER}
    return sum(1 for k in range(function.n_instructions()) if function.instruction_id(k) not in skip)
