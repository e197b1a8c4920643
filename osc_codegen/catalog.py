"""The function catalogue: every generated function, declared once, and the options.

Each :class:`FunctionSpec` names a public C function ``NAME_<key>``, its arguments
and outputs (shapes in terms of the robot, units in the docs), the paper's
equations, the traced quantities it returns, how its return code is decided, and
Pinocchio's value of each output. Everything else is derived from :data:`FUNCTIONS`:
the CasADi functions (functions.py), the header's comments and the manifest
(render.py), the Python methods (binding.py), the comparison with Pinocchio
(verify.py) and the C API reference (``docs/api.md``, :func:`api_reference`).
Adding a function is an entry here and the expressions it returns in taskspace.py.

This module imports neither CasADi nor Pinocchio: the runtime reads it too.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

from .errors import UsageError

#: The task axes in their fixed order, ``[linear; angular]``.
TASK_AXES = ("x", "y", "z", "rx", "ry", "rz")
#: Named subsets a user can give instead of a list.
TASK_ALIASES = {"all": TASK_AXES, "position": ("x", "y", "z"), "orientation": ("rx", "ry", "rz")}
#: ``world``: origin at the tip, root axes (Pinocchio's LOCAL_WORLD_ALIGNED); ``local``: the tip frame (LOCAL).
TASK_FRAMES = ("world", "local")
#: ``recursive``: the paper's O(n) recursions (the product). ``naive``: M by CRBA, its
#: Cholesky factor and ``J M⁻¹ Jᵀ`` (naive.py), the baseline it is measured against.
ALGORITHMS = ("recursive", "naive")
#: The C type of every number.
REALS = ("double", "float")
#: Internal frames traced: the URDF's, the DH-like ones (frames.py), or both, the cheaper kept per function.
FRAMINGS = ("auto", "urdf", "dh")
#: The forms of the generated code (compact.py): "auto" picks by the rule of functions.compact_form.
FORMS = ("auto", "straight", "compact")
#: Pivot thresholds relative to Ω's largest diagonal entry: well above rounding
#: (1e-16 in double, 6e-8 in float), well below any usable pose.
DEFAULT_PIVOT_THRESHOLD = {"double": 1e-12, "float": 1e-6}
#: A function with more operations than this is cut into equal stages of at most this many
#: (split.py). gcc -O2 compiles a block of this size in about 2 s; below it nothing changes
#: (every function of a 7-joint arm is a third of it). 0 turns the cutting off.
STAGE_OPERATIONS = 10000
#: ``--form auto``: a function whose straight-line form has more operations takes the
#: compact form (docs/generated-c.md, "The compact form": measured on Baxter, b1-z1 and Talos).
COMPACT_OPERATIONS = 12000
#: The smallest stage that is allowed (0 turns staging off).
MIN_STAGE_OPERATIONS = 1000
#: A runtime payload's ten numbers: mass [kg], centre of mass in the tip frame [m], and the
#: rotational inertia about the centre of mass in tip axes [kg m^2].
PAYLOAD_LAYOUT = ("m", "cx", "cy", "cz", "Ixx", "Ixy", "Ixz", "Iyy", "Iyz", "Izz")

#: Extra outputs of every function that factors Ω: its pivots and its diagonal,
#: read by the C wrapper to decide the return code.
FACTOR_OUTPUTS = ("pivots", "omega_diag")
#: Extra outputs of the whole-body law beside FACTOR_OUTPUTS: the pivots and the diagonal of
#: the 6 × 6 Gram matrix of the stance contacts' base columns, for its return code 2.
STANCE_OUTPUTS = ("stance_pivots", "stance_diag")
#: The base's velocities, which no joint torque acts on: the rows of J_c,b's Gram matrix.
BASE_DOFS = 6

#: Argument sizes: vectors of ``nq``, ``nv``, ``task_dim``, 3 or 10 entries, matrices
#: (column-major) ``task_dim × task_dim``, ``task_dim × nv`` and 3 × 3, or one
#: number passed by value; with contact frames also ``na`` (the actuated joints, nv − 6),
#: ``contacts`` (one per contact frame) and ``contact_dim`` (the contacts' rows).
SIZES = ("nq", "nv", "task_dim", "3", "10", "task_dim^2", "task_dim*nv", "3x3", "scalar", "na", "contacts",
         "contact_dim")

#: How a function's C wrapper decides its return code.
#: ``none``: always 0. ``factor``: Ω's Cholesky pivots against the relative threshold.
#: ``damped``: ``damping`` must be finite and > 0; the pivots then only need to be finite.
#: ``stance``: ``factor``, then (code 2) the stance's Gram matrix's pivots against the same threshold.
#: ``damped_stance``: ``damped`` (code 1), the contact rows' pivots as ``factor`` (code 1), then code 2 as ``stance``.
CHECKS = ("none", "factor", "damped", "stance", "damped_stance")

#: What each check returns, in words (the manifest and the API reference).
RETURNS = {
    "none": "0",
    "factor": "0, or 1 where Omega is not safely positive definite (every output set to NaN)",
    "damped": "0, or 1 where damping is not finite and > 0 or q is not finite (every output set to NaN)",
    "stance": "0; 2 where a stance weight is negative or not finite (checked first); 1 where Omega is not safely "
              "positive definite; 2 where the stance contacts cannot balance the base (their base columns' Gram "
              "matrix has a pivot below the threshold); every output NaN where not 0",
    "damped_stance": "0; 1 where damping is not finite and > 0 (checked first), 2 where a stance weight is negative "
                     "or not finite; 1 where q is not finite or Omega's contact rows are not safely positive definite; "
                     "2 where the stance cannot balance the base; every output NaN where not 0",
}

#: Where a function is compared with Pinocchio, by its check: an undamped factor only where
#: cond(Ω) is bounded, a damped one where cond(Ω + damping·1) is.
COMPARED_WHERE = {"none": "always", "factor": "well_conditioned", "damped": "damped_well_conditioned",
                  "stance": "balanced", "damped_stance": "damped_balanced"}


@dataclass(frozen=True)
class Argument:
    """One argument of a C function: its name, its size in terms of the robot, and what it is."""

    name: str
    size: str  # one of SIZES
    doc: str  # ASCII: it goes into the generated C
    source: str = ""  # the traced expression an output is filled from (default: its name)
    default: Any = None  # the Python binding's default: None (required), "zeros", or a number

    def __post_init__(self) -> None:
        if self.size not in SIZES:
            raise ValueError(f"argument '{self.name}': size '{self.size}' is not one of {SIZES}")
        if not self.doc.isascii():
            raise ValueError(f"argument '{self.name}': its doc goes into C comments and must be ASCII")

    @property
    def traced(self) -> str:
        return self.source or self.name

    @property
    def scalar(self) -> bool:
        return self.size == "scalar"


#: Pinocchio's value of each output, from a :class:`~osc_codegen.reference.ReferenceValues`
#: and the call's inputs by name.
ReferenceOutputs = Callable[[Any, dict[str, Any]], tuple[Any, ...]]


@dataclass(frozen=True)
class FunctionSpec:
    """A public C function ``NAME_<key>``."""

    key: str
    inputs: tuple[Argument, ...]
    outputs: tuple[Argument, ...]
    check: str  # one of CHECKS
    summary: str  # ASCII: it goes into the generated C
    equations: str
    reference: ReferenceOutputs = field(compare=False, repr=False)

    def __post_init__(self) -> None:
        if self.check not in CHECKS:
            raise ValueError(f"function '{self.key}': check '{self.check}' is not one of {CHECKS}")
        if not self.summary.isascii():
            raise ValueError(f"function '{self.key}': its summary goes into C comments and must be ASCII")
        names = [a.name for a in self.inputs + self.outputs]
        if len(set(names)) != len(names):
            raise ValueError(f"function '{self.key}': an argument name appears twice")

    @property
    def factored(self) -> bool:
        """It factors Ω, so CasADi also returns the pivots and Ω's diagonal."""
        return self.check != "none"

    @property
    def refuses_damping(self) -> bool:
        """It takes a damping, and refuses one that is not finite and > 0 (code 1)."""
        return self.check in ("damped", "damped_stance")

    @property
    def balances_stance(self) -> bool:
        """It balances the base by the stance contacts' forces: code 2 where they cannot."""
        return self.check in ("stance", "damped_stance")

    @property
    def check_outputs(self) -> tuple[str, ...]:
        """The extra outputs its return code is decided from (FACTOR_OUTPUTS, STANCE_OUTPUTS)."""
        return (FACTOR_OUTPUTS if self.factored else ()) + (STANCE_OUTPUTS if self.balances_stance else ())

    @property
    def damping(self) -> str:
        """Which rows of Ω its factor damps: ``none``, ``all`` (the damped twins), ``tasks``
        (the whole-body law's damped twin: not the contact rows, which would let a stance
        foot accelerate)."""
        return {"damped": "all", "damped_stance": "tasks"}.get(self.check, "none")

    @property
    def needs_contacts(self) -> bool:
        """It exists only where the task stack starts with contact frames (``--contact``)."""
        return any(a.size in ("na", "contacts", "contact_dim") for a in self.inputs + self.outputs)

    @property
    def uses_compliance(self) -> bool:
        """It needs Ω (eq. 58): it factors it or returns it."""
        return self.factored or any(a.traced == "omega" for a in self.outputs)

    @property
    def compared_where(self) -> str:
        """One of the values of :data:`COMPARED_WHERE`."""
        return COMPARED_WHERE[self.check]

    @property
    def method(self) -> str:
        """The Python binding's method name: the key, with a trailing ``_`` where it is a keyword."""
        return "lambda_" if self.key == "lambda" else self.key


_Q = Argument("q", "nq", "joint coordinates [rad, m], base to tip")
_QD = Argument("qd", "nv", "joint velocities [rad/s, m/s]")
_F = Argument("f", "task_dim", "tip force [force; moment] in the task frame [N, N m]")
_DAMPING = Argument("damping", "scalar", "added to Omega's diagonal before inverting; finite, > 0", default=1e-4)
_LAMBDA = Argument("lambda", "task_dim^2", "operational-space inertia, column-major")
_LAMBDA_DAMPED = Argument("lambda", "task_dim^2", "(Omega + damping 1)^-1, column-major")
_OMEGA = Argument("omega", "task_dim^2", "operational-space compliance J M^-1 J^T, column-major")
_MU = Argument("mu", "task_dim", "Coriolis/centrifugal force (the paper's c(0))")
_P = Argument("p", "task_dim", "gravity force (the paper's g(0))")
# Beside Lambda, mu and p are taken through Lambda's rotated factor (taskspace.TipBasis.solve_beside_inverse).
_MU_BESIDE_LAMBDA = replace(_MU, source="mu_beside_lambda")
_P_BESIDE_LAMBDA = replace(_P, source="p_beside_lambda")
_TAU = Argument("tau", "nv", "joint torques [N m] (forces [N] for prismatic joints)")
PAYLOAD = Argument("payload", "10", "tip payload: mass [kg], centre of mass (3) [m] in the tip frame, "
                   "inertia about it Ixx Ixy Ixz Iyy Iyz Izz [kg m^2] in tip axes (whatever --frame)")
_A_DES = Argument("a_des", "task_dim", "commanded task acceleration [m/s^2; rad/s^2] in the task frame")
_TAU0 = Argument("tau0", "nv", "posture torque, applied in the task's dynamically consistent null space "
                 "(none where TASK_DIM = NV: then it has no effect)", default="zeros")
_TAU_OSC = Argument("tau", "nv", "joint torques of the law [N m] (forces [N] for prismatic joints)", "osc_tau")
_TAU_OSC_DAMPED = Argument("tau", "nv", "joint torques of the damped law [N m, N]", "osc_tau")
_POS = Argument("pos", "3", "tip position in the root frame [m]")
_ROT = Argument("rot", "3x3", "rotation root <- tip (the tip's axes in root coordinates), column-major")
_JACOBIAN = Argument("J", "task_dim*nv", "task Jacobian in the task frame, column-major")
_BIAS = Argument("a", "task_dim", "Jdot qd: the task acceleration at zero joint acceleration")
_JOINT_GRAVITY = Argument("g", "nv", "joint torques that hold the robot still against gravity")
_STANCE = Argument("stance", "contacts", "per contact frame, its weight: 0 in swing (no force), 1 in stance; "
                   "a weight w > 0 shares the force as least sum |f_k|^2 / w_k (finite, >= 0, else code 2)")
_A_DES_ROWS = Argument("a_des", "task_dim", "commanded acceleration of every row, the contact frames' first "
                       "[m/s^2; rad/s^2] in the task frame: 0 holds a stance contact")
_TAU0_ACTUATED = Argument("tau0_actuated", "na", "posture torque of the actuated joints, applied in the null "
                          "space of every row (none where TASK_DIM = NV: then it has no effect)", default="zeros")
_TASK_DAMPING = replace(_DAMPING, doc="added to Omega's task rows' diagonal (not the contacts') before inverting; "
                        "finite, > 0")
_TAU_ACTUATED = Argument("tau", "na", "the actuated joints' torques [N m] (forces [N] for prismatic joints)",
                         "wbc_tau")
_CONTACT_FORCE = Argument("force", "contact_dim", "force the ground applies to the robot at each contact, its "
                          "rows [force; moment about the contact point] in its task frame [N, N m]; 0 in swing",
                          "wbc_force")

FUNCTIONS: tuple[FunctionSpec, ...] = (
    FunctionSpec("lambda", (_Q,), (_LAMBDA,), "factor",
                 "Lambda(q) = (J M^-1 J^T)^-1, the operational-space inertia", "eqs. 37, 58, 12",
                 lambda ref, x: (ref.lambda_,)),
    FunctionSpec("coriolis", (_Q, _QD), (_MU,), "factor",
                 "mu(q, qd) = Lambda (J M^-1 C qd - Jdot qd), the Coriolis/centrifugal force",
                 "eqs. 37, 58, 62-72, 65",
                 lambda ref, x: (ref.mu,)),
    FunctionSpec("gravity", (_Q,), (_P,), "factor",
                 "p(q) = Lambda J M^-1 g, the gravity force", "eqs. 37, 58, 69-72, 65",
                 lambda ref, x: (ref.p,)),
    FunctionSpec("jtf", (_Q, _F), (_TAU,), "none",
                 "tau = J^T f, the joint torques that produce a tip force", "eq. 39",
                 lambda ref, x: (ref.jtf(x["f"]),)),
    FunctionSpec("dynamics", (_Q, _QD), (_LAMBDA, _MU_BESIDE_LAMBDA, _P_BESIDE_LAMBDA), "factor",
                 "Lambda, mu and p at once, sharing the sweeps and the factor",
                 "eqs. 37, 58, 62-72, 12, 65",
                 lambda ref, x: (ref.lambda_, ref.mu, ref.p)),
    FunctionSpec("omega", (_Q,), (_OMEGA,), "none",
                 "Omega(q) = J M^-1 J^T, the operational-space compliance (defined at every pose)",
                 "eqs. 37, 58, 60-61",
                 lambda ref, x: (ref.omega,)),
    FunctionSpec("lambda_damped", (_Q, _DAMPING), (_LAMBDA_DAMPED,), "damped",
                 "(Omega + damping 1)^-1: a damped Lambda, finite through singular poses",
                 "eqs. 37, 58, 12",
                 lambda ref, x: ref.damped(x["damping"])[:1]),
    FunctionSpec("dynamics_damped", (_Q, _QD, _DAMPING), (_LAMBDA_DAMPED, _MU_BESIDE_LAMBDA, _P_BESIDE_LAMBDA),
                 "damped",
                 "Lambda, mu and p with (Omega + damping 1) in place of Omega",
                 "eqs. 37, 58, 62-72, 12, 65",
                 lambda ref, x: ref.damped(x["damping"])),
    FunctionSpec("osc", (_Q, _QD, _A_DES, _TAU0), (_TAU_OSC,), "factor",
                 "tau = J^T (Lambda a_des + mu + p) + (1 - J^T Jbar^T) tau0, the operational-space law",
                 "eqs. 37, 58, 62-72, 65, 39",
                 lambda ref, x: (ref.osc(x["a_des"], x["tau0"]),)),
    FunctionSpec("osc_damped", (_Q, _QD, _A_DES, _TAU0, _DAMPING), (_TAU_OSC_DAMPED,), "damped",
                 "the law with (Omega + damping 1) in place of Omega, finite through singular poses",
                 "eqs. 37, 58, 62-72, 65, 39",
                 lambda ref, x: (ref.osc(x["a_des"], x["tau0"], x["damping"]),)),
    FunctionSpec("wbc", (_Q, _QD, _STANCE, _A_DES_ROWS, _TAU0_ACTUATED), (_TAU_ACTUATED, _CONTACT_FORCE), "stance",
                 "the whole-body law: the osc law on the contact and task rows, its base wrench balanced by "
                 "the stance contacts' forces (least norm), returned as joint torques and contact forces",
                 "eqs. 37, 58, 62-72, 65, 39; J_c,b^T f = Gamma_b",
                 lambda ref, x: ref.whole_body(x["stance"], x["a_des"], x["tau0_actuated"])),
    FunctionSpec("wbc_damped", (_Q, _QD, _STANCE, _A_DES_ROWS, _TAU0_ACTUATED, _TASK_DAMPING),
                 (_TAU_ACTUATED, _CONTACT_FORCE), "damped_stance",
                 "the whole-body law with damping added to the task rows of Omega (not to the contacts'), "
                 "finite through the tasks' singular poses",
                 "eqs. 37, 58, 62-72, 65, 39; J_c,b^T f = Gamma_b",
                 lambda ref, x: ref.whole_body(x["stance"], x["a_des"], x["tau0_actuated"], x["damping"])),
    FunctionSpec("pose", (_Q,), (_POS, _ROT), "none",
                 "the tip's position and rotation in the root frame", "eq. 2 (forward kinematics)",
                 lambda ref, x: (ref.position, ref.rotation)),
    FunctionSpec("jacobian", (_Q,), (_JACOBIAN,), "none",
                 "J(q), the task Jacobian, by forward kinematics", "forward kinematics",
                 lambda ref, x: (ref.jacobian,)),
    FunctionSpec("bias_acceleration", (_Q, _QD), (_BIAS,), "none",
                 "Jdot qd, the tip's task acceleration at zero joint acceleration", "eqs. 69-72 at qdd = 0",
                 lambda ref, x: (ref.bias_acceleration,)),
    FunctionSpec("joint_gravity", (_Q,), (_JOINT_GRAVITY,), "none",
                 "g(q), the joint-space gravity torque (for a posture task)", "Newton-Euler at qd = qdd = 0",
                 lambda ref, x: (ref.joint_gravity,)),
)

#: The catalogue by key.
BY_KEY: dict[str, FunctionSpec] = {spec.key: spec for spec in FUNCTIONS}


def parse_task(text: str) -> tuple[str, ...]:
    """``x,y,z`` (any subset of TASK_AXES, put in its order), or ``position``, ``orientation``, ``all``."""
    if text in TASK_ALIASES:
        return TASK_ALIASES[text]
    axes = [a.strip() for a in text.split(",") if a.strip()]
    unknown = [a for a in axes if a not in TASK_AXES]
    if unknown or not axes:
        raise UsageError(f"--task '{text}': axes are {', '.join(TASK_AXES)} (or {', '.join(TASK_ALIASES)})")
    if len(set(axes)) != len(axes):
        raise UsageError(f"--task '{text}' names an axis twice")
    return tuple(a for a in TASK_AXES if a in axes)


def _one_of(what: str, value: str, choices: tuple[str, ...]) -> None:
    if value not in choices:
        raise UsageError(f"unknown {what} '{value}' (choose from {', '.join(choices)})")


@dataclass(frozen=True)
class GenerationOptions:
    """Choices that change the generated code, checked on construction, so the Python API
    and the command line make the same C for the same options.

    ``pivot_threshold`` left at None takes the real type's default
    (:data:`DEFAULT_PIVOT_THRESHOLD`): rounding differs by eight orders of magnitude."""

    frame: str = "world"  # one of TASK_FRAMES
    pivot_threshold: float | None = None  # relative to the largest diagonal entry of Ω; None: the real's default
    real: str = "double"  # one of REALS
    task: tuple[str, ...] = TASK_AXES  # the task axes, a subset of TASK_AXES in its order
    extra_tasks: tuple[tuple[str, ...], ...] = ()  # the axes of the second, third, ... task frames
    payload: bool = False  # a runtime tip payload (10 numbers) after q in every function
    algorithm: str = "recursive"  # one of ALGORITHMS; "naive" only as a baseline and cross-check
    framing: str = "auto"  # one of FRAMINGS: the internal frames traced (beside ``frame``, the task frame)
    functions: tuple[str, ...] = ()  # the keys of FUNCTIONS to generate; () for all of them
    stage_operations: int = STAGE_OPERATIONS  # longer functions are cut into stages (split.py); 0: never
    batch: bool = False  # also a lane-parallel twin NAME_<key>_batch of every function (lanes.py)
    contacts: int = 0  # the first ``contacts`` task frames are contact frames (--contact): the whole-body law
    form: str = "auto"  # one of FORMS: straight-line code, or the regular steps as called kernels (compact.py)

    def __post_init__(self) -> None:
        _one_of("task frame", self.frame, TASK_FRAMES)
        _one_of("real type", self.real, REALS)
        _one_of("algorithm", self.algorithm, ALGORITHMS)
        _one_of("internal frames", self.framing, FRAMINGS)
        _one_of("code form", self.form, FORMS)
        object.__setattr__(self, "task", tuple(self.task))
        object.__setattr__(self, "extra_tasks", tuple(tuple(t) for t in self.extra_tasks))
        object.__setattr__(self, "functions", tuple(self.functions))
        for task in self.tasks:
            if not task or any(a not in TASK_AXES for a in task) or list(task) != [a for a in TASK_AXES if a in task]:
                raise UsageError(f"task {','.join(task)}: a non-empty subset of {','.join(TASK_AXES)} in that order")
        unknown = [key for key in self.functions if key not in BY_KEY]
        if unknown:
            raise UsageError(f"--functions: unknown {', '.join(unknown)} (choose from {', '.join(BY_KEY)})")
        if self.pivot_threshold is None:
            object.__setattr__(self, "pivot_threshold", DEFAULT_PIVOT_THRESHOLD[self.real])
        if not 0.0 <= self.pivot_threshold < 1.0:
            raise UsageError(f"--pivot-threshold {self.pivot_threshold} must be in [0, 1)")
        if not isinstance(self.contacts, int) or isinstance(self.contacts, bool):
            raise UsageError(f"contacts must be a whole number of task frames, got {self.contacts!r}")
        if not 0 <= self.contacts < len(self.tasks):
            raise UsageError(f"{self.contacts} contact frames need at least one task frame (--tip) after them")
        if self.functions and not self.contacts and any(BY_KEY[key].needs_contacts for key in self.functions):
            wanted = ", ".join(key for key in self.functions if BY_KEY[key].needs_contacts)
            raise UsageError(f"--functions {wanted}: the whole-body law needs contact frames (--contact FRAME)")
        if not isinstance(self.batch, bool):
            raise UsageError(f"batch must be True or False, got {self.batch!r}")
        if self.stage_operations < 0 or 0 < self.stage_operations < MIN_STAGE_OPERATIONS:
            raise UsageError(f"--stage-operations {self.stage_operations}: give 0 (never cut) or at least "
                             f"{MIN_STAGE_OPERATIONS}")

    @property
    def tasks(self) -> tuple[tuple[str, ...], ...]:
        """Every task frame's axes, in task order (one for a single tip)."""
        return (self.task, *self.extra_tasks)

    @property
    def task_dim(self) -> int:
        """The rows of the stacked task vector: the sum over the task frames."""
        return sum(len(task) for task in self.tasks)

    @property
    def contact_dim(self) -> int:
        """The contact frames' rows, the first of the stacked task vector."""
        return sum(len(task) for task in self.tasks[:self.contacts])

    @property
    def contact_rows(self) -> list[tuple[int, int]]:
        """Each contact frame's rows of the stacked task vector, ``(start, end)``."""
        starts = [sum(len(task) for task in self.tasks[:k]) for k in range(self.contacts + 1)]
        return list(zip(starts, starts[1:]))

    @property
    def task_indices(self) -> list[int]:
        """The first (or only) task frame's rows among ``x y z rx ry rz``."""
        return [TASK_AXES.index(axis) for axis in self.task]

    @property
    def rows_per_tip(self) -> list[list[int]]:
        """Each task frame's rows among ``x y z rx ry rz``."""
        return [[TASK_AXES.index(axis) for axis in task] for task in self.tasks]

    def specs(self) -> tuple[FunctionSpec, ...]:
        """FUNCTIONS as generated with these options: the chosen ones, in FUNCTIONS' order;
        with a runtime payload, every function takes it right after ``q``."""
        specs = tuple(spec for spec in FUNCTIONS if (not self.functions or spec.key in self.functions)
                      and (self.contacts or not spec.needs_contacts))
        if not self.payload:
            return specs
        return tuple(replace(spec, inputs=(spec.inputs[0], PAYLOAD, *spec.inputs[1:])) for spec in specs)


def argument_shape(size: str, nq: int, nv: int, task_dim: int, tips: int = 1, contacts: int = 0,
                   contact_dim: int = 0) -> list[int]:
    """The manifest's shape of an argument: ``[]`` for a scalar, ``[k]`` or ``[rows, cols]``;
    with several task frames a point (``3``), rotation (``3x3``) or payload (``10``) is one per
    tip, ``[3, tips]``, ``[3, 3, tips]``, ``[10, tips]`` (column-major: tip k's after tip k−1's)."""
    per_tip = [] if tips == 1 else [tips]
    shapes = {"nq": [nq], "nv": [nv], "task_dim": [task_dim], "3": [3, *per_tip], "10": [10, *per_tip],
              "task_dim^2": [task_dim, task_dim], "task_dim*nv": [task_dim, nv], "3x3": [3, 3, *per_tip],
              "scalar": [], "na": [nv - BASE_DOFS], "contacts": [contacts], "contact_dim": [contact_dim]}
    return shapes[size]


def casadi_name(prefix: str, key: str) -> str:
    """CasADi's name for a function: a letter first, no consecutive underscores (CasADi's
    rule, stricter than C's). It is static in the generated C, so only needs to be unique there."""
    words = [w for w in prefix.split("_") if w]
    return "_".join(["osc", *words, key])


def size_words(size: str, name: str, tips: int = 1) -> str:
    """``task_dim^2`` → ``UR5_TASK_DIM * UR5_TASK_DIM``: an argument's size as the header says it."""
    NAME = name.upper()
    per_tip = "" if tips == 1 else f" * {NAME}_TIPS"
    words = {"task_dim^2": f"{NAME}_TASK_DIM * {NAME}_TASK_DIM", "task_dim*nv": f"{NAME}_TASK_DIM * {NAME}_NV",
             "na": f"{NAME}_NA", "contacts": f"{NAME}_CONTACTS", "contact_dim": f"{NAME}_CONTACT_DIM",
             "3": "3" + per_tip, "10": "10" + per_tip, "3x3": "3 * 3" + per_tip, "scalar": "by value"}
    return words.get(size, f"{NAME}_{size.upper()}")


def c_signature(spec: FunctionSpec, name: str, real: str = "double") -> str:
    """``int NAME_key(const double *q, ..., double *out)``: the header's prototype."""
    params = [f"{real} {a.name}" if a.scalar else f"const {real} *{a.name}" for a in spec.inputs]
    params += [f"{real} *{a.name}" for a in spec.outputs]
    return f"int {name}_{spec.key}({', '.join(params)})"


def lane_kernel_name(name: str, key: str) -> str:
    """The static function that runs ``NAME_key`` on NAME_LANES robots (its stages add 0, 1, ...)."""
    return f"{name}_{key}_lanes"


def batch_signature(spec: FunctionSpec, name: str, real: str = "double") -> str:
    """``long NAME_key_batch(long count, const double *q, ..., double *out, int *status)``: the
    batch twin's prototype. Every argument is an array of ``count`` blocks, a scalar one too."""
    params = ["long count"] + [f"const {real} *{a.name}" for a in spec.inputs]
    params += [f"{real} *{a.name}" for a in spec.outputs] + ["int *status"]
    return f"long {name}_{spec.key}_batch({', '.join(params)})"


def api_reference() -> str:
    """``docs/api.md``: the C API, one section per catalogue entry (checked by the golden test)."""
    lines = [
        "# C API reference",
        "",
        "Every function a generated folder can hold, for a robot prefix `NAME` (the `--name`",
        "option; `double` is `float` in a `--real float` build). This page is made from the",
        "function catalogue, `osc_codegen/catalog.py`, by `python tests/update_golden.py`; a",
        "test fails when it is out of date. With `--payload`, every function takes",
        "`const double *payload` (10 numbers) right after `q`. Arrays are column-major;",
        "`NAME_NQ`, `NAME_NV` and `NAME_TASK_DIM` are defined in `NAME.h`. Conventions: [conventions.md](conventions.md).",
        "",
        "With several task frames (`--tip` given k times) the task vector stacks the frames' rows,",
        "`NAME_TIPS` is k, and a position, rotation or payload is one per tip (`3 * NAME_TIPS`,",
        "`3 * 3 * NAME_TIPS`, `10 * NAME_TIPS`). With `--contact` frames (a floating base), the stack",
        "starts with their rows and `NAME_wbc` exists; `NAME_NA` is NV − 6 (the actuated joints),",
        "`NAME_CONTACTS` the contact frames and `NAME_CONTACT_DIM` their rows. With `--batch`, each function also has a twin",
        "`long NAME_F_batch(long count, <its arguments, each an array of count blocks>, int *status)`",
        "([generated-c.md](generated-c.md), \"Many robots per call\").",
        "",
        "| function | computes | paper |",
        "|---|---|---|",
    ]
    lines += [f"| [`NAME_{s.key}`](#name_{s.key}) | {s.summary.replace('|', '/')} | {s.equations} |" for s in FUNCTIONS]
    for spec in FUNCTIONS:
        lines += ["", f"## NAME_{spec.key}", "", "```c", c_signature(spec, "NAME") + ";", "```", "",
                  f"{spec.summary} [{spec.equations}].", "",
                  "| argument | direction | size | meaning |", "|---|---|---|---|"]
        lines += [f"| `{a.name}` | {direction} | {size_words(a.size, 'NAME')} | {a.doc.replace('|', '/')} |"
                  for direction, group in (("in", spec.inputs), ("out", spec.outputs)) for a in group]
        binding_args = ", ".join(_binding_parameter(a) for a in spec.inputs)
        lines += ["", f"Returns {RETURNS[spec.check]}. Compared with Pinocchio {_COMPARED_WORDS[spec.compared_where]}.",
                  f"Python: `robot.{spec.method}({binding_args})`."]
    return "\n".join(lines) + "\n"


_COMPARED_WORDS = {
    "always": "at every sampled pose",
    "well_conditioned": "where cond(Omega) <= 1e6",
    "damped_well_conditioned": "where cond(Omega + damping 1) <= 1e6",
    "balanced": "where cond(Omega) <= 1e6 and the stance's Gram matrix J_c,b^T W J_c,b has cond <= 1e6 "
                "(tests/test_legged.py also checks its torques in Pinocchio's rigid-contact dynamics)",
    "damped_balanced": "where cond(Omega + damping P) <= 1e6 (P: 1 on the task rows) and the stance's Gram "
                       "matrix has cond <= 1e6",
}


def _binding_parameter(a: Argument) -> str:
    if a.default is None:
        return a.name
    return f"{a.name}=None" if a.default == "zeros" else f"{a.name}={a.default!r}"
