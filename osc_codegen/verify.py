"""Stage 5: compare a compiled folder with Pinocchio, and inspect its C.

Used by the test suite and by ``osc-codegen verify``. Each function's Pinocchio
value and where it is compared come from the catalogue (catalog.py). The measure:
for one call, the Frobenius norm of
the difference over the Frobenius norm of Pinocchio's value (2-norms for
vectors); poses where cond(Ω) exceeds ``cond_max`` are counted apart, since
there even two ways of computing Λ in Pinocchio disagree at that level.
"""

from __future__ import annotations

import math
import subprocess
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .catalog import BY_KEY, FUNCTIONS, casadi_name, lane_kernel_name
from .errors import ModelError
from .reference import Reference
from .runtime import GeneratedLibrary

#: The largest relative error allowed, and the cond(Ω) beyond which the undamped factoring
#: functions are left out, per real type: double as the test suite asserts; float as its
#: float build test (error ≤ cond(Ω)·7e-8 measured).
TOLERANCE = {"double": 1e-9, "float": 1e-4}
COND_MAX = {"double": 1e6, "float": 1e3}


@dataclass
class Comparison:
    """Largest relative error of each function against Pinocchio, over the well-conditioned poses."""

    samples: int = 0
    ill_conditioned: int = 0
    max_error: dict[str, float] = field(default_factory=dict)
    failed_calls: dict[str, int] = field(default_factory=dict)
    compared: dict[str, int] = field(default_factory=dict)  # calls compared, per function
    conditioning: list[tuple[float, float]] = field(default_factory=list)  # (cond(M), cond(Ω)) per sample

    def record(self, key: str, error: float) -> None:
        self.max_error[key] = max(self.max_error.get(key, 0.0), error if error == error else np.inf)  # NaN: inf

    def fail(self, key: str) -> None:
        self.failed_calls[key] = self.failed_calls.get(key, 0) + 1


def relative_error(value: np.ndarray, reference: np.ndarray) -> float:
    """``‖value − reference‖ / ‖reference‖``; the absolute error where the reference is 0, or
    round-off of 0 (a norm below ZERO_NORM: Pinocchio's J̇ q̇ of the base frame in local rows,
    whose exact value is 0, comes out near 1e-15). The norms are correctly rounded sums (math.fsum),
    so the measure is the same on every processor."""
    reference = np.asarray(reference, dtype=float)
    difference = np.asarray(value, dtype=float) - reference
    scale = math.sqrt(math.fsum(np.ravel(reference * reference)))
    return math.sqrt(math.fsum(np.ravel(difference * difference))) / (scale if scale > ZERO_NORM else 1.0)


#: A reference norm below this is round-off of an exact zero, in every unit the package uses.
ZERO_NORM = 1e-12


class TracedFunctions:
    """The built CasADi functions, called as a compiled folder is (GeneratedLibrary.call): what
    generation checks before it writes anything. A call's return code is 1 where an output is
    not finite, as the C's factor check would say (the trace has no return code)."""

    def __init__(self, built, nv: int, task_dim: int):
        self.nv, self.task_dim = nv, task_dim
        self._built = {b.spec.key: b for b in built}
        self.inputs = {b.spec.key: [a.name for a in b.spec.inputs] for b in built}

    def call(self, key: str, *args) -> tuple[int, list[np.ndarray]]:
        outputs = [np.array(value) for value in self._built[key].function.call([*args, 1.0])]
        return (0 if all(np.all(np.isfinite(v)) for v in outputs) else 1), outputs


def compare_with_reference(lib: "GeneratedLibrary | TracedFunctions", reference: Reference, samples: int,
                           seed: int = 0, cond_max: float = 1e6, damping: float = 1e-4) -> Comparison:
    """Every function of ``lib`` against the reference (Pinocchio; MuJoCo for an MJCF file)
    at ``samples`` random configurations, velocities and tip forces. The undamped factoring functions are compared where
    cond(Ω) ≤ ``cond_max``, the damped ones where cond(Ω + damping·1) ≤ ``cond_max``,
    the others everywhere."""
    rng = np.random.default_rng(seed)
    result = Comparison()
    inputs_of = lib.inputs
    with_payload = any("payload" in names for names in inputs_of.values())
    for _ in range(samples):
        inputs = {
            "q": reference.random_configuration(rng),
            "qd": rng.uniform(-2.0, 2.0, lib.nv),
            "f": rng.normal(size=lib.task_dim) * 10.0,
            "a_des": rng.normal(size=lib.task_dim),
            "tau0": rng.normal(size=lib.nv) * 5.0,
            "damping": damping,
        }
        if reference.contact_rows:  # each contact in stance three times in four; τ₀ on the actuated joints
            inputs["stance"] = (rng.uniform(size=len(reference.contact_rows)) < 0.75).astype(float)
            inputs["tau0_actuated"] = rng.normal(size=lib.nv - 6) * 5.0
        if with_payload:
            inputs["payload"] = reference.random_payload(rng)
        ref = reference.values(inputs["q"], inputs["qd"], inputs.get("payload"))
        result.samples += 1
        eye = np.eye(lib.task_dim)
        cond_omega = float(np.linalg.cond(ref.omega))
        well_conditioned = cond_omega <= cond_max
        damped_well_conditioned = np.linalg.cond(ref.omega + damping * eye) <= cond_max
        result.ill_conditioned += not well_conditioned
        result.conditioning.append((float(np.linalg.cond(ref.mass_matrix)), cond_omega))
        compare = {"always": True, "well_conditioned": well_conditioned,
                   "damped_well_conditioned": damped_well_conditioned,
                   "balanced": False, "damped_balanced": False}
        if "stance" in inputs and balanced(ref, inputs["stance"], cond_max):
            compare["balanced"] = well_conditioned
            compare["damped_balanced"] = bool(np.linalg.cond(ref.omega + ref.task_damping(damping)) <= cond_max)
        for key, names in inputs_of.items():
            spec = BY_KEY[key]
            if not compare[spec.compared_where]:
                continue
            rc, outputs = lib.call(key, *[inputs[name] for name in names])
            result.compared[key] = result.compared.get(key, 0) + 1
            if rc != 0:
                result.fail(key)
                result.record(key, np.inf)
                continue
            for value, target in zip(outputs, spec.reference(ref, inputs)):
                target = np.asarray(target)
                result.record(key, relative_error(np.reshape(value, target.shape, order="F"), target))
    return result


def balanced(ref, stance: np.ndarray, cond_max: float) -> bool:
    """The stance contacts can balance the base, with margin: cond(J_c,bᵀ W J_c,b) ≤ ``cond_max``."""
    return bool(np.linalg.cond(ref.stance_gram(stance)) <= cond_max)


def reference_for(robot, options, payload: bool = False) -> tuple[Reference, str]:
    """The reference a robot's functions are checked against, and its name: MuJoCo's own
    dynamics for an MJCF file (what a MuJoCo user simulates), Pinocchio's for a URDF, for a
    run-time payload, and for a floating base the file does not have (``--floating-base``)."""
    if robot.mujoco is not None and not payload:
        import mujoco

        from .reference_mujoco import MujocoReference

        return MujocoReference(robot, options), f"MuJoCo {mujoco.__version__} (its compiled model)"
    import pinocchio as pin

    return Reference.of(robot, options), f"Pinocchio {pin.__version__}"


#: Generation checks its own traced functions at this many random states (seeded) before it
#: writes anything: a few are enough, since lost digits show at every state.
GENERATION_SAMPLES = 6
GENERATION_SEED = 2026


@dataclass(frozen=True)
class Accuracy:
    """What generation measured: each function's largest relative error against the
    reference (None where no state let it be compared), to two significant digits: what a
    reader needs, and the manifest's bytes must be the same on every processor (the
    reference is mpmath's and the norms correctly rounded sums; what is left is libm's sin
    and cos inside CasADi, docs/conventions.md, "Reproducible output")."""

    errors: dict[str, float | None]
    reference: str
    tolerance: float = TOLERANCE["double"]
    samples: int = GENERATION_SAMPLES
    seed: int = GENERATION_SEED

    def __post_init__(self) -> None:
        if any(e is not None and not e >= 0.0 for e in self.errors.values()):
            raise ValueError(f"errors must be None or >= 0: {self.errors}")

    @property
    def inaccurate(self) -> dict[str, float]:
        """The functions beyond the tolerance, with their errors."""
        return {key: e for key, e in self.errors.items() if e is not None and e > self.tolerance}

    def summary(self) -> dict:
        """The manifest's record of the check (the errors are per function)."""
        return {"reference": self.reference, "samples": self.samples, "seed": self.seed, "tolerance": self.tolerance,
                "cond_max": COND_MAX["double"], "within_tolerance": not self.inaccurate}


def check_at_generation(robot, built, options, allow_inaccurate: bool = False) -> Accuracy:
    """Each built function at GENERATION_SAMPLES states against Pinocchio's joint-space
    quantities of the model solved at 40 digits (reference.PreciseValues: the errors are the
    functions' own, and the same on every processor, so the manifest can hold them; for an
    MJCF file, Pinocchio's model of MuJoCo's compiled one, which ``verify`` compares with
    MuJoCo itself). The traced CasADi functions are evaluated in double whatever the C's real
    type: nothing is compiled. Beyond the tolerance it refuses, naming the functions, unless
    ``allow_inaccurate``, which only warns: the C would be wrong without a word otherwise."""
    import pinocchio as pin

    reference, against = Reference.of(robot, options, precise=True), f"Pinocchio {pin.__version__}, at 40 digits"
    result = compare_with_reference(TracedFunctions(built, robot.chain.nv, options.task_dim), reference,
                                    GENERATION_SAMPLES, GENERATION_SEED, COND_MAX["double"])
    errors = {b.spec.key: result.max_error.get(b.spec.key) for b in built}
    accuracy = Accuracy({key: None if e is None else _two_digits(e) for key, e in errors.items()}, against)
    if accuracy.inaccurate:
        listed = ", ".join(f"{key} ({e:.1e})" for key, e in accuracy.inaccurate.items())
        what = (f"{robot.urdf_name}: {listed} off {against} by more than {accuracy.tolerance:g} (relative) at "
                f"{GENERATION_SAMPLES} random states")
        if not allow_inaccurate:
            raise ModelError(f"{what}; nothing written. Where the robot itself defeats double precision "
                             "(osc-codegen verify prints cond(M) and cond(Omega)), --allow-inaccurate writes the "
                             "folder anyway, with the errors in its manifest")
        warnings.warn(f"{what}; written anyway (--allow-inaccurate), the errors are in the manifest", stacklevel=2)
    return accuracy


def _two_digits(error: float) -> float:
    return float(f"{error:.1e}") if math.isfinite(error) else math.inf


def stack_usage(folder: Path, manifest: dict, build_dir: Path, compiler: str = "gcc",
                optimisation: str = "-O2", flags: tuple[str, ...] = ()) -> dict[str, int]:
    """Bytes of stack each public function needs, from ``-fstack-usage`` with inlining off:
    the wrapper plus CasADi's entry point plus the CasADi function it calls (the whole
    static call chain); with ``--batch`` also each twin (``KEY_batch``): the twin, its lane
    kernel and the deeper of its stages and its layout's load and store (``flags`` choose
    the lane width, e.g. ``-mavx2``). Raises if any frame is dynamic (a VLA or alloca);
    "dynamic,bounded", gcc's word for a fixed frame it realigns for wide vectors, counts
    as its size."""
    name = manifest["name"]
    build_dir.mkdir(parents=True, exist_ok=True)
    obj = build_dir / f"{name}_stack.o"
    subprocess.run([compiler, "-std=c99", optimisation, *flags, "-fno-inline", "-fstack-usage", "-c",
                    str(folder / f"{name}.c"), "-o", str(obj)], check=True, capture_output=True, text=True)
    frames: dict[str, int] = {}
    for line in obj.with_suffix(".su").read_text().splitlines():
        location, size, kind = line.split("\t")
        if kind.strip() not in ("static", "dynamic,bounded"):
            raise RuntimeError(f"{location}: stack frame is {kind.strip()}")
        function = location.rsplit(":", 1)[-1].split(".")[0]
        frames[function] = max(frames.get(function, 0), int(size))
    helpers = max((frames[f] for f in frames if f.endswith(("_factor_ok", "_fill_nan"))), default=0)
    usage = {}
    generated = [spec for spec in FUNCTIONS if spec.key in manifest["functions"]]
    kernels = max((size for f, size in frames.items() if f.startswith(casadi_name(name, "k"))), default=0)
    index = 0  # CasADi numbers its bodies f0, f1, ... in this order (the straight-line functions)
    for spec in generated:
        entry = casadi_name(name, spec.key)
        if manifest["functions"][spec.key].get("form") == "compact":
            # compact_c.py's function, the deeper of its parts, and the deepest kernel they call
            parts = [size for f, size in frames.items() if f.startswith(f"{entry}_part")]
            chain, deeper = [f"{name}_{spec.key}", entry], max(parts, default=0) + kernels
        else:
            chain, deeper = [f"{name}_{spec.key}", entry, f"{name}__f{index}"], 0
            index += 1
        missing = [f for f in chain[1:] if f not in frames]
        if missing:
            raise RuntimeError(f"no stack frame for {', '.join(missing)} in {obj.with_suffix('.su')}")
        usage[spec.key] = sum(frames.get(f, 0) for f in chain) + deeper + helpers
        if manifest.get("batch"):
            twin, kernel = manifest["functions"][spec.key]["batch_symbol"], lane_kernel_name(name, spec.key)
            if twin not in frames or kernel not in frames:
                raise RuntimeError(f"no stack frame for {twin} and {kernel} in {obj.with_suffix('.su')}")
            stages = [size for f, size in frames.items() if f.startswith(kernel) and f[len(kernel):].isdigit()]
            # The kernel calls its stages, then (not inside them) the layout's load and store.
            moves = max(frames.get(f"{name}_{f}", 0) for f in ("load", "store")) + frames.get(f"{name}_transpose", 0)
            usage[f"{spec.key}_batch"] = frames[twin] + frames[kernel] + max([*stages, moves]) + helpers
    return usage
