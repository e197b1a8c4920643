"""Stage 3: the generated functions, their names, arguments and CasADi graphs.

One fixed list (:data:`FUNCTIONS`) says what each public C function takes and
returns; the manifest, the header and the verification are all derived from
it. :func:`build_functions` traces the recursions once for a chain and wraps
each public function's outputs into a :class:`casadi.Function`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import casadi as ca

from . import naive
from . import recursions as rec
from .frames import reframe
from .model import Chain, ModelError
from .split import STAGE_OPERATIONS, split_function
from .spatial import Sym6, rotate_sym6, rotate_symmetric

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
    size: str  # one of SIZES
    doc: str  # ASCII: it goes into the generated C
    source: str = ""  # the traced expression it is filled from (default: its name)

    @property
    def traced(self) -> str:
        return self.source or self.name


#: Argument sizes: vectors of ``nq``, ``nv``, ``task_dim`` or 3 entries, matrices
#: (column-major) ``task_dim × task_dim``, ``task_dim × nv`` and 3 × 3, or one
#: number passed by value.
SIZES = ("nq", "nv", "task_dim", "3", "10", "task_dim^2", "task_dim*nv", "3x3", "scalar")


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

    @property
    def uses_compliance(self) -> bool:
        """It needs Ω (eq. 58): it factors it or returns it."""
        return self.factored or _OMEGA in self.outputs


_Q = Argument("q", "nq", "joint coordinates [rad, m], base to tip")
_QD = Argument("qd", "nv", "joint velocities [rad/s, m/s]")
_F = Argument("f", "task_dim", "tip force [force; moment] in the task frame [N, N m]")
_DAMPING = Argument("damping", "scalar", "added to Omega's diagonal before inverting; finite, > 0")
_LAMBDA = Argument("lambda", "task_dim^2", "operational-space inertia, column-major")
_LAMBDA_DAMPED = Argument("lambda", "task_dim^2", "(Omega + damping 1)^-1, column-major")
_OMEGA = Argument("omega", "task_dim^2", "operational-space compliance J M^-1 J^T, column-major")
_MU = Argument("mu", "task_dim", "Coriolis/centrifugal force (the paper's c(0))")
_P = Argument("p", "task_dim", "gravity force (the paper's g(0))")
# Beside Lambda, mu and p are taken through Lambda's rotated factor (_TipBasis.solve_beside_inverse).
_MU_BESIDE_LAMBDA = replace(_MU, source="mu_beside_lambda")
_P_BESIDE_LAMBDA = replace(_P, source="p_beside_lambda")
_TAU = Argument("tau", "nv", "joint torques [N m] (forces [N] for prismatic joints)")
_PAYLOAD = Argument("payload", "10", "tip payload: mass [kg], centre of mass (3) [m] in the task frame, "
                    "inertia about it Ixx Ixy Ixz Iyy Iyz Izz [kg m^2]")
_A_DES = Argument("a_des", "task_dim", "commanded task acceleration [m/s^2; rad/s^2] in the task frame")
_TAU0 = Argument("tau0", "nv", "posture torque, applied in the task's dynamically consistent null space "
                 "(none where TASK_DIM = NV: then it has no effect)")
_TAU_OSC = Argument("tau", "nv", "joint torques of the law [N m] (forces [N] for prismatic joints)", "osc_tau")
_TAU_OSC_DAMPED = Argument("tau", "nv", "joint torques of the damped law [N m, N]", "osc_tau")
_POS = Argument("pos", "3", "tip position in the root frame [m]")
_ROT = Argument("rot", "3x3", "rotation root <- tip (the tip's axes in root coordinates), column-major")
_JACOBIAN = Argument("J", "task_dim*nv", "task Jacobian in the task frame, column-major")
_BIAS = Argument("a", "task_dim", "Jdot qd: the task acceleration at zero joint acceleration")
_JOINT_GRAVITY = Argument("g", "nv", "joint torques that hold the robot still against gravity")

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
    FunctionSpec("dynamics", (_Q, _QD), (_LAMBDA, _MU_BESIDE_LAMBDA, _P_BESIDE_LAMBDA), "factor",
                 "Lambda, mu and p at once, sharing the sweeps and the factor",
                 "eqs. 37, 58, 62-72, 12, 65"),
    FunctionSpec("omega", (_Q,), (_OMEGA,), "none",
                 "Omega(q) = J M^-1 J^T, the operational-space compliance (defined at every pose)",
                 "eqs. 37, 58, 60-61"),
    FunctionSpec("lambda_damped", (_Q, _DAMPING), (_LAMBDA_DAMPED,), "damped",
                 "(Omega + damping 1)^-1: a damped Lambda, finite through singular poses",
                 "eqs. 37, 58, 12"),
    FunctionSpec("dynamics_damped", (_Q, _QD, _DAMPING), (_LAMBDA_DAMPED, _MU_BESIDE_LAMBDA, _P_BESIDE_LAMBDA),
                 "damped",
                 "Lambda, mu and p with (Omega + damping 1) in place of Omega",
                 "eqs. 37, 58, 62-72, 12, 65"),
    FunctionSpec("osc", (_Q, _QD, _A_DES, _TAU0), (_TAU_OSC,), "factor",
                 "tau = J^T (Lambda a_des + mu + p) + (1 - J^T Jbar^T) tau0, the operational-space law",
                 "eqs. 37, 58, 62-72, 65, 39"),
    FunctionSpec("osc_damped", (_Q, _QD, _A_DES, _TAU0, _DAMPING), (_TAU_OSC_DAMPED,), "damped",
                 "the law with (Omega + damping 1) in place of Omega, finite through singular poses",
                 "eqs. 37, 58, 62-72, 65, 39"),
    FunctionSpec("pose", (_Q,), (_POS, _ROT), "none",
                 "the tip's position and rotation in the root frame", "eq. 2 (forward kinematics)"),
    FunctionSpec("jacobian", (_Q,), (_JACOBIAN,), "none",
                 "J(q), the task Jacobian, by forward kinematics", "forward kinematics"),
    FunctionSpec("bias_acceleration", (_Q, _QD), (_BIAS,), "none",
                 "Jdot qd, the tip's task acceleration at zero joint acceleration", "eqs. 69-72 at qdd = 0"),
    FunctionSpec("joint_gravity", (_Q,), (_JOINT_GRAVITY,), "none",
                 "g(q), the joint-space gravity torque (for a posture task)", "Newton-Euler at qd = qdd = 0"),
)


#: ``recursive``: the paper's O(n) recursions (the product). ``naive``: M by CRBA, its
#: Cholesky factor and ``J M⁻¹ Jᵀ`` (see naive.py), the baseline it is measured against.
ALGORITHMS = ("recursive", "naive")


@dataclass(frozen=True)
class GenerationOptions:
    """Choices that change the generated code."""

    frame: str = "world"  # "world" (LOCAL_WORLD_ALIGNED) or "local" (LOCAL)
    pivot_threshold: float = 1e-12  # relative to the largest diagonal entry of Ω
    real: str = "double"  # the C type of every number: "double" or "float"
    task: tuple[str, ...] = TASK_AXES  # the task axes, a subset of TASK_AXES in its order
    payload: bool = False  # a runtime tip payload (10 numbers) after q in every function
    algorithm: str = "recursive"  # one of ALGORITHMS; "naive" only as a baseline and cross-check
    frames: str = "auto"  # internal frames: "urdf", "dh" (frames.reframe), or "auto": the cheaper
    functions: tuple[str, ...] = ()  # the keys of FUNCTIONS to generate; () for all of them
    stage_operations: int = STAGE_OPERATIONS  # longer functions are cut into stages (split.py); 0: never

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
    frames: str = "urdf"  # the internal frames traced: "urdf" (as the file lays them out) or "dh" (frames.reframe)
    compliance_columns: int | None = None  # bodies eq. 58 carried as columns (None: naive, or no Ω)


def argument_shape(size: str, chain: Chain, task_dim: int) -> list[int]:
    """The manifest's shape of an argument: ``[]`` for a scalar, ``[k]`` or ``[rows, cols]``."""
    nq, nv = chain.nq, chain.nv
    shapes = {"nq": [nq], "nv": [nv], "task_dim": [task_dim], "3": [3], "10": [10], "task_dim^2": [task_dim, task_dim],
              "task_dim*nv": [task_dim, nv], "3x3": [3, 3], "scalar": []}
    return shapes[size]


def argument_size(arg: Argument, chain: Chain, task_dim: int) -> int:
    """The number of entries of an argument (1 for a scalar)."""
    size = 1
    for extent in argument_shape(arg.size, chain, task_dim):
        size *= extent
    return size


def build_functions(chain: Chain, options: GenerationOptions, prefix: str) -> tuple[BuiltFunction, ...]:
    """Trace the recursions for ``chain`` and build one CasADi function per public function.

    The recursions are traced in both internal frames (the URDF's, and the DH-like
    frames of :mod:`osc_codegen.frames`); each function is kept in the one where it
    has the fewest operations."""
    if options.algorithm not in ALGORITHMS:
        raise ValueError(f"unknown algorithm '{options.algorithm}' (choose from {', '.join(ALGORITHMS)})")
    if options.frame not in rec.TASK_FRAMES:
        raise ValueError(f"unknown task frame '{options.frame}' (choose from {', '.join(rec.TASK_FRAMES)})")
    m = options.task_dim
    n = len(chain.path) + chain.v_offset  # the coordinates that move the tip
    if n < m:
        raise ModelError(
            f"the chain to '{chain.tip}' has {n} moving joints: a {m}-D task needs at least {m} "
            f"(choose fewer task axes with --task, e.g. --task position)"
        )
    if options.algorithm == "naive" and chain.base is not None:
        raise ModelError("--algorithm naive (the baseline) has no floating base: use the recursions (the default)")
    check_dynamics(chain, options)
    symbols = {"q": ca.SX.sym("q", chain.nq), "qd": ca.SX.sym("qd", chain.nv), "f": ca.SX.sym("f", m),
               "a_des": ca.SX.sym("a_des", m), "tau0": ca.SX.sym("tau0", chain.nv),
               "payload": ca.SX.sym("payload", 10),
               "damping": ca.SX.sym("damping"), "one": ca.SX.sym("one")}
    framings = {"urdf": chain, "dh": reframe(chain)}
    if options.frames != "auto":
        framings = {options.frames: framings[options.frames]}
    candidates = [_build(framed, options, prefix, symbols, label) for label, framed in framings.items()]
    # Each function in the frames where it costs least: they give the same numbers to rounding,
    # and one choice for the whole package left UR5's snapped `lambda` 20 operations dearer.
    cheapest = [min(versions, key=lambda built: built.ops) for versions in zip(*candidates)]
    # Counted as traced; the long ones are then cut into stages for the compiler (split.py).
    return tuple(replace(b, function=split_function(b.function, options.stage_operations)) for b in cheapest)


def _build(chain: Chain, options: GenerationOptions, prefix: str, symbols: dict[str, ca.SX],
           frames: str = "urdf") -> tuple[BuiltFunction, ...]:
    # The numerator of every reciprocal is an input that the C wrapper sets to 1. With the
    # number 1, CasADi rewrites each product x·(1/d) as x/d: Panda's `dynamics` had 119
    # divisions for its 13 pivots. In a float build it also keeps C from dividing in double
    # precision (CasADi prints `1./x`, a double literal).
    traced = _trace(chain, options, symbols, symbols["one"])
    built = []
    for spec in function_specs(options):
        results = traced.results[spec.check == "damped"]
        # Dense: CasADi writes only the structural nonzeros of a sparse output, and a
        # structural zero (a Jacobian entry, an axis of the pose) must still be written.
        outputs = [ca.densify(results[a.traced]) for a in spec.outputs]
        names = [a.name for a in spec.outputs]
        if spec.factored:
            outputs += [results[name] for name in FACTOR_OUTPUTS]
            names += list(FACTOR_OUTPUTS)
        inputs = [a.name for a in spec.inputs] + ["one"]
        function = ca.Function(
            casadi_name(prefix, spec.key),
            [symbols[name] for name in inputs],
            outputs,
            inputs,
            names,
            {"cse": True},
        )
        built.append(BuiltFunction(spec, function, rec.count_operations(function), frames,
                                   traced.columns if spec.uses_compliance else None))
    return tuple(built)


def function_specs(options: GenerationOptions) -> tuple[FunctionSpec, ...]:
    """FUNCTIONS as generated with ``options``: the chosen ones, in FUNCTIONS' order; with
    a runtime payload, every function takes it right after ``q``."""
    specs = FUNCTIONS
    if options.functions:
        known = {spec.key for spec in FUNCTIONS}
        unknown = [key for key in options.functions if key not in known]
        if unknown:
            raise ModelError(f"--functions: unknown {', '.join(unknown)} (choose from {', '.join(s.key for s in FUNCTIONS)})")
        specs = tuple(spec for spec in FUNCTIONS if spec.key in options.functions)
    if not options.payload:
        return specs
    return tuple(replace(spec, inputs=(spec.inputs[0], _PAYLOAD, *spec.inputs[1:])) for spec in specs)


@dataclass(frozen=True)
class _Trace:
    """Every output expression: ``results[False]`` with Ω itself, ``results[True]`` with
    ``Ω + damping·1``; and how many bodies eq. 58 carried as columns (None: naive route)."""

    results: dict[bool, dict[str, ca.SX]]
    columns: int | None


def _trace(chain: Chain, options: GenerationOptions, symbols: dict[str, ca.SX], one=1.0) -> _Trace:
    """Every output expression, traced once (common subexpressions are shared); see _Trace. ``one`` is the
    numerator of every reciprocal, the input ``one`` (see _build); a float build also doubles
    by adding it (spatial.Turn.of).

    A task subspace keeps the selected rows of the task-frame quantities: Ω is the
    selected block of the full Ω (so Λ is its inverse, not a block of the full Λ),
    ``μ = −Λ S β̇``, and ``f`` fills the selected entries of the tip force.

    The law (design note, section 4): with ``β̇(τ₀) = J M⁻¹ (τ₀ − h) + J̇ q̇`` the tip
    acceleration that ``τ₀`` alone produces (one articulated-body sweep at ``τ = τ₀``),
    ``Jᵀ (Λ a + μ + p) + (1 − Jᵀ J̄ᵀ) τ₀ = τ₀ + Jᵀ Λ (a − S β̇(τ₀))``: one solve with
    the factor of Ω and one force sweep, Λ never formed."""
    q, qd, frame = symbols["q"], symbols["qd"], options.frame
    rows, m = options.task_indices, options.task_dim
    kin = rec.link_transforms(chain, q, one if options.real == "float" else 1.0)
    poses = rec.frame_poses(chain, kin)
    position, R_tip = poses[-1]
    # A world-frame quantity needs the tip point, not the tip's axes: it is computed at the
    # point in the last body's axes, which R_task (root ← last body) takes to the root.
    task_kin, R_task = (rec.at_tip_point(kin), poses[-2][1]) if frame == "world" else (kin, None)
    # Where it can, a world-frame task also ends before the last joint's turn, and R_task is
    # then root ← those axes (recursions.before_last_turn): J̇ q̇ needs nothing else, the
    # sweeps also the last row of τ̄ turned (_recursive_parts).
    ended = rec.before_last_turn(chain, task_kin) if frame == "world" else None
    sweep_kin, R_task = (task_kin, R_task) if ended is None else (ended.kin, ended.R)
    bias = rec.task_acceleration(rec.bias_tip_acceleration(chain, sweep_kin, qd), frame, R_task)[rows]
    # J by forward kinematics (for NAME_jacobian and the naive route): cheaper than
    # differentiating eq. 39's sweep (Panda 287 against 620 operations).
    jacobian = rec.task_jacobian(chain, kin, frame, rows)
    # Without a null space (as many task axes as velocities) τ₀ drops out of the law exactly,
    # 1 − Jᵀ J̄ᵀ = 0: it is left out, which saves the cancellation τ₀ − Jᵀ Λ J M⁻¹ τ₀.
    tau0 = symbols["tau0"] if m < chain.nv else None
    if options.algorithm == "recursive":
        tau = _task_torques(chain, kin, rows, frame)(symbols["f"])
        parts = _recursive_parts(chain, kin, task_kin, ended, options, symbols, one, R_task, tau0)
    else:
        parts = _naive_parts(chain, kin, options, symbols, one, jacobian, bias, tau0)
        tau = parts.torques(symbols["f"])
    basis = parts.basis
    damping = symbols["damping"]
    traced = {}
    for damped in (False, True):
        factor = rec.cholesky(parts.omega + damping * ca.SX.eye(m), min_pivot=damping, one=one) if damped \
            else rec.cholesky(parts.omega, one=one)
        traced[damped] = {
            "lambda": ca.reshape(basis.inverse_to_task(factor), m * m, 1),
            "omega": ca.reshape(basis.matrix_to_task(parts.omega), m * m, 1),
            "mu": -basis.to_task(rec.solve(factor, parts.velocity)),
            "p": -basis.to_task(rec.solve(factor, parts.gravity)),
            "mu_beside_lambda": -basis.solve_beside_inverse(factor, parts.velocity),
            "p_beside_lambda": -basis.solve_beside_inverse(factor, parts.gravity),
            "tau": tau,
            "osc_tau": (tau0 if tau0 is not None else 0)
            + parts.torques(rec.solve(factor, basis.to_basis(symbols["a_des"]) - parts.posture)),
            "pos": position,
            "rot": ca.reshape(R_tip, 9, 1),
            "J": ca.reshape(jacobian, m * chain.nv, 1),
            "a": bias,
            "g": rec.joint_gravity_torques(chain, kin, parts.inertias),
            "pivots": factor.pivots,
            "omega_diag": ca.diag(parts.omega),
        }
    return _Trace(traced, parts.columns)


@dataclass(frozen=True)
class _TaskParts:
    """What the factor of Ω is combined with, all in the factor's coordinates (``basis``):
    Ω, the task accelerations ``S β̇`` without torques (velocity part, gravity part) and at
    ``τ = τ₀`` with both (the law's; ``τ = 0`` where there is no null space), the map
    ``f → (S J)ᵀ f``, and the body inertias."""

    omega: ca.SX
    velocity: ca.SX
    gravity: ca.SX
    posture: ca.SX
    torques: Callable[[ca.SX], ca.SX]
    inertias: list[Sym6]
    basis: "_TaskBasis | _TipBasis"
    columns: int | None = None  # bodies eq. 58 carried as columns (recursions.Columns)


def _task_torques(chain: Chain, kin: rec.Kinematics, rows: list[int], frame: str) -> Callable[[ca.SX], ca.SX]:
    """``f ↦ (S J)ᵀ f`` by eq. 39: ``f`` fills the selected rows of the tip force."""

    def torques(task_force: ca.SX) -> ca.SX:
        force = ca.SX.zeros(len(TASK_AXES))
        for k, row in enumerate(rows):
            force[row] = task_force[k]
        return rec.joint_torques(chain, kin, force, frame)

    return torques


def _recursive_parts(chain: Chain, kin: rec.Kinematics, task_kin: rec.Kinematics, ended: rec.BeforeLastTurn | None,
                     options: GenerationOptions, symbols: dict[str, ca.SX], one, R_task: ca.SX | None,
                     tau0: ca.SX | None) -> _TaskParts:
    """The paper's sweeps. ``kin`` carries the payload (in tip axes) into the articulated
    inertias; the sweeps after them use ``task_kin``: a world-frame task ends them at the
    tip point in the last body's axes, never in the tip's, and, where ``ended`` is given,
    before the last joint's turn (recursions.before_last_turn); ``R_task`` is root ← the
    axes they end in. The bias forces stay in body axes (``task_kin``).
    For one of whole blocks (x,y,z and/or rx,ry,rz) the factor works in those axes:
    ``Ω_world = R̂ Ω R̂ᵀ`` with ``R̂ = diag(R_task, ..)`` orthogonal, so Ω's factor serves
    (``Ω + d·1`` alike), μ and p are rotated as vectors at the end, and the law never
    rotates at all."""
    rows, frame, qd = options.task_indices, options.frame, symbols["qd"]
    art = rec.articulated_inertias(chain, kin, one, symbols["payload"] if options.payload else None)
    kin = task_kin
    path = None if ended is None else (ended.kin, ended.articulated(art))
    swept = (kin, art) if path is None else path
    columns = rec.cheapest_columns(chain, *swept)
    W = rec.compliance_sweep(chain, *swept, columns)
    motions = (rec.free_tip_acceleration(chain, kin, art, qd, gravity=False, path=path),
               rec.free_tip_acceleration(chain, kin, art, None, gravity=True, R_last=R_task, path=path),
               rec.free_tip_acceleration(chain, kin, art, qd, gravity=True, tau=tau0, R_last=R_task, path=path))
    kin = swept[0]
    tip_basis = _tip_basis(rows, R_task) if frame == "world" else None
    if tip_basis is None:
        omega = rec.task_compliance(W, frame, R_task)[rows, rows]
        accelerations = [rec.task_acceleration(motion, frame, R_task)[rows] for motion in motions]
        torques, basis = _task_torques(chain, kin, rows, frame), _TaskBasis()
    else:
        omega = rec.task_compliance(W, "local", None)[rows, rows]
        accelerations = [rec.classical_acceleration(motion)[rows] for motion in motions]
        torques, basis = _task_torques(chain, kin, rows, "local"), tip_basis
    return _TaskParts(omega, *accelerations, torques, list(art.I), basis, columns)


def _naive_parts(chain: Chain, kin: rec.Kinematics, options: GenerationOptions, symbols: dict[str, ca.SX],
                 one, jacobian: ca.SX, bias: ca.SX, tau0: ca.SX | None) -> _TaskParts:
    """The naive route (naive.py), in the task's coordinates: J M⁻¹ Jᵀ with M's factor."""
    inertias = rec.body_inertias(chain, kin, symbols["payload"] if options.payload else None)
    joints = naive.joint_space(chain, kin, inertias, jacobian, symbols["qd"], one)
    return _TaskParts(
        omega=joints.compliance(),
        velocity=joints.tip_acceleration(-joints.c, bias),
        gravity=-ca.mtimes(jacobian, joints.solve(joints.g)),
        posture=joints.tip_acceleration((tau0 if tau0 is not None else 0) - joints.c - joints.g, bias),
        torques=lambda task_force: ca.mtimes(jacobian.T, task_force),
        inertias=inertias,
        basis=_TaskBasis(),
    )


class _TaskBasis:
    """The factor works in the task's own coordinates: nothing to rotate."""

    @staticmethod
    def to_task(v: ca.SX) -> ca.SX:
        return v

    @staticmethod
    def to_basis(v: ca.SX) -> ca.SX:
        return v

    @staticmethod
    def matrix_to_task(M: ca.SX) -> ca.SX:
        return M

    @staticmethod
    def inverse_to_task(factor: rec.Cholesky) -> ca.SX:
        return rec.inverse(factor)

    @staticmethod
    def solve_beside_inverse(factor: rec.Cholesky, v: ca.SX) -> ca.SX:
        return rec.solve(factor, v)


@dataclass(frozen=True)
class _TipBasis:
    """``R̂ = diag(R, ...)``, one ``R`` per selected whole block: the last body's axes (at
    the tip point) → root axes."""

    R: ca.SX
    blocks: int  # 1 or 2

    def to_task(self, v: ca.SX) -> ca.SX:
        return ca.vertcat(*[ca.mtimes(self.R, v[3 * b:3 * b + 3]) for b in range(self.blocks)])

    def to_basis(self, v: ca.SX) -> ca.SX:
        return ca.vertcat(*[ca.mtimes(self.R.T, v[3 * b:3 * b + 3]) for b in range(self.blocks)])

    def matrix_to_task(self, M: ca.SX) -> ca.SX:
        """``R̂ M R̂ᵀ`` for a symmetric ``M``."""
        if self.blocks == 1:
            return rotate_symmetric(self.R, M)
        return rotate_sym6(self.R, Sym6(M[0:3, 0:3], M[0:3, 3:6], M[3:6, 3:6])).dense()

    def inverse_to_task(self, factor: rec.Cholesky) -> ca.SX:
        """``R̂ Ω⁻¹ R̂ᵀ = Nᵀ D⁻¹ N`` with ``N = L⁻¹ R̂ᵀ``: the rotation meets the triangular
        factor, not the full Λ."""
        return rec.gram(self._rotated_factor(factor), factor.inv_diag)

    def solve_beside_inverse(self, factor: rec.Cholesky, v: ca.SX) -> ca.SX:
        """``R̂ Ω⁻¹ v = Nᵀ D⁻¹ L⁻¹ v`` with inverse_to_task's ``N``: where Λ is computed too,
        ``Nᵀ`` (27 non-zeros) costs less than the back substitution and the rotation of
        ``to_task(solve(factor, v))`` (Panda's `dynamics`: 12 operations fewer per vector)."""
        y = rec.divide_by_pivots(factor, rec.forward_substitution(factor, v))
        return ca.mtimes(self._rotated_factor(factor).T, y)

    def _rotated_factor(self, factor: rec.Cholesky) -> ca.SX:
        """``N = L⁻¹ R̂ᵀ`` by forward substitution on the columns of ``R̂ᵀ``, without forming
        ``L⁻¹`` (Panda's `lambda`: 19 operations fewer; built again where needed, CSE merges it)."""
        columns = ca.SX.eye(3 * self.blocks)  # R̂ᵀ's column c is to_basis(e_c)
        return ca.horzcat(*[rec.forward_substitution(factor, self.to_basis(columns[:, c]))
                            for c in range(columns.shape[1])])


def _tip_basis(rows: list[int], R_tip: ca.SX) -> _TipBasis | None:
    """The tip basis where the task rows are whole blocks (``x,y,z`` and/or ``rx,ry,rz``)."""
    selected = set(rows)
    blocks = [b for b in (0, 3) if selected & {b, b + 1, b + 2}]
    if any(not {b, b + 1, b + 2} <= selected for b in blocks):
        return None
    return _TipBasis(R_tip, len(blocks))


def casadi_name(prefix: str, key: str) -> str:
    """CasADi's name for a function: a letter first, no consecutive underscores (CasADi's
    rule, stricter than C's). It is static in the generated C, so only needs to be unique there."""
    words = [w for w in prefix.split("_") if w]
    return "_".join(["osc", *words, key])


def check_dynamics(chain: Chain, options: GenerationOptions, samples: int = 8) -> None:
    """What must hold for the functions to exist, from one trace evaluated at q = 0 and at
    ``samples`` seeded random poses (it depends on q):

    - every joint's ``D_i = S_iᵀ I^A_i S_i`` (eq. 37) is positive at every pose, else its body
      and everything it carries have no inertia about its axis and M is singular;
    - a floating base's articulated inertia ``I^A_0`` (its ``D``) is positive definite;
    - the task's compliance Ω (the selected block, in the task frame) is regular at some
      pose, else a task direction cannot be moved by the joints and every call returns 1."""
    import numpy as np

    q = ca.SX.sym("q", chain.nq)
    kin = rec.link_transforms(chain, q)
    art = rec.articulated_inertias(chain, kin)
    R_tip = rec.tip_pose(chain, kin)[1] if options.frame == "world" else None
    rows = options.task_indices
    omega = rec.task_compliance(rec.compliance_sweep(chain, kin, art), options.frame, R_tip)[rows, rows]
    pivots = art.base.factor.pivots if art.base is not None else ca.SX(1.0)
    evaluate = ca.Function("check", [q], [ca.vertcat(*art.D), pivots, omega])
    reachable = False
    for joints, sample in _samples(chain, samples):
        D, base_pivots, omega_value = (np.array(x) for x in evaluate(sample))
        values = D.ravel()
        scale = max(float(np.nanmax(np.abs(values))), 1e-300)
        for link, value in zip(chain.links, values):
            if not value > 1e-12 * scale:
                raise ModelError(
                    f"joint '{link.joint}': D = S^T I^A S is {value:.3g} at q = {np.round(joints, 3).tolist()}: "
                    "the bodies it moves have no inertia about its axis, so the mass matrix is singular"
                )
        base_pivots = base_pivots.ravel()
        if not base_pivots.min() > 1e-12 * max(float(np.nanmax(np.abs(base_pivots))), 1e-300):
            raise ModelError(
                f"the floating base '{chain.base.joint}': its articulated inertia is not positive definite "
                f"at joint positions {np.round(joints, 3).tolist()} (the robot has no mass or no rotational inertia)"
            )
        eigenvalues = np.linalg.eigvalsh(omega_value)
        reachable = reachable or eigenvalues.min() > 1e-12 * max(float(np.abs(eigenvalues).max()), 1e-300)
    if not reachable:
        raise ModelError(
            f"the task {','.join(options.task)} at '{chain.tip}' ({options.frame} frame) is singular at every pose "
            f"tried: the joints cannot move the tip along some task axis, so Lambda does not exist; choose other "
            f"axes with --task"
        )


def _samples(chain: Chain, count: int):
    """q = 0 and ``count`` seeded random poses within the limits, clipped to ±π (where a URDF
    writes none or ``lower="0" upper="0"``, ±π); a floating base at rest."""
    import numpy as np

    rng = np.random.default_rng(0)
    limited = [link.lower < link.upper for link in chain.links]
    lo = np.array([max(link.lower, -np.pi) if ok else -np.pi for link, ok in zip(chain.links, limited)])
    hi = np.array([min(link.upper, np.pi) if ok else np.pi for link, ok in zip(chain.links, limited)])
    base_q = [0.0] * 6 + [1.0] if chain.base is not None else []
    for joints in [np.zeros(chain.n)] + [rng.uniform(lo, hi) for _ in range(count)]:
        yield joints, np.concatenate([base_q, joints])
