"""What the tests share: the robots they run on, a generator that makes and compiles each
robot once per run, and the comparison with Pinocchio at the suite's one tolerance.
(conftest.py holds only fixtures.)"""

from __future__ import annotations

import contextlib
import fcntl
import functools
import hashlib
import pickle
from dataclasses import dataclass
from pathlib import Path

from osc_codegen.catalog import STAGE_OPERATIONS, TASK_AXES, GenerationOptions
from osc_codegen.examples import EXAMPLES
from osc_codegen.model import LoadedRobot, RobotSpec, c_identifier, load_robot
from osc_codegen.output import write_folder
from osc_codegen.reference import Reference
from osc_codegen.render import Package, generate_package
from osc_codegen.runtime import STRICT_FLAGS, GeneratedLibrary, compile_shared
from osc_codegen.verify import TOLERANCE as TOLERANCES

REPO = Path(__file__).resolve().parent.parent
ROBOTS = ("panda", "ur5")  # the first pair: every check runs on them
STAGED = "panda_staged"  # Panda cut into stages of 1000 operations: the C checks run on it too
COMPACT = "baxter_compact"  # Baxter's two grippers in the compact form (compact.py): the C checks run on it too
FRAMES = ("world", "local")
DATA = Path(__file__).resolve().parent / "data"
#: MJCF files in MuJoCo's style that the twin and float tests build beside the examples: the
#: walker (its root body has three joints; two feet, x,z each) and an arm with a ball joint.
MJCF_BUILDS = {
    "mjcf_walker": (RobotSpec(DATA / "mjcf_walker.xml", "sole_r", extra_tips=(("sole_l", ()),)),
                    {"task": ("x", "z"), "extra_tasks": (("x", "z"),)}),
    "mjcf_ball_arm": (RobotSpec(DATA / "mjcf_ball_arm.xml", "tool"), {}),
}


def mjcf_build(robot: str, **more) -> tuple[LoadedRobot, GenerationOptions]:
    """An MJCF_BUILDS robot, loaded (its warnings, the walker's damping, are test_mjcf.py's), and
    its options with ``more`` set."""
    import warnings

    spec, options = MJCF_BUILDS[robot]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return load_robot(spec), GenerationOptions(**options, **more)


@dataclass(frozen=True)
class Generated:
    robot: LoadedRobot
    package: Package
    folder: Path
    library: GeneratedLibrary
    reference: Reference


class Generator:
    """Generates a robot once per run (:meth:`package`, for the tests that read text) and
    writes and compiles it with gcc under the strict flags once (:meth:`example`, :meth:`spec`):
    the example robots at -O2, as a product is built; variants at -O1, where the numbers are
    what is checked and gcc takes about half the time.

    "Once per run" holds across pytest-xdist's workers too: they share ``root``
    (conftest.py), and the first worker to need a package or a library makes it while it
    holds that item's lock; the others wait for it and read it from ``root``."""

    def __init__(self, root: Path):
        self.root = root
        root.mkdir(parents=True, exist_ok=True)

    @contextlib.contextmanager
    def _holding(self, item: str):
        """This process alone makes ``item`` while inside."""
        with open(self.root / f"{item}.lock", "w") as lock:
            fcntl.flock(lock, fcntl.LOCK_EX)
            yield

    def package(self, robot: str) -> Package:
        """An example robot's package as ``osc-codegen --example ROBOT`` makes it: text only."""
        example = EXAMPLES[robot]
        options = example.options()
        return self._generate(example.spec(), "world", options.task, False, "recursive", "auto",
                              STAGE_OPERATIONS, options.extra_tasks)[2]

    @functools.lru_cache(maxsize=None)
    def example(self, robot: str, frame: str = "world", optimisation: str = "-O2") -> Generated:
        if robot == STAGED:  # Panda with every long function cut into stages (split.py)
            return self.spec(EXAMPLES["panda"].spec(), frame, f"{robot}_{frame}", optimisation=optimisation,
                             stage_operations=1000)
        if robot == COMPACT:  # Baxter's two grippers, every function in the compact form
            options = EXAMPLES["baxter_two_hands"].options()
            return self.spec(EXAMPLES["baxter_two_hands"].spec(), frame, f"{robot}_{frame}", options.task,
                             optimisation, extra_tasks=options.extra_tasks, form="compact")
        example = EXAMPLES[robot]
        options = example.options()
        return self.spec(example.spec(), frame, f"{robot}_{frame}", options.task, optimisation,
                         extra_tasks=options.extra_tasks)

    @functools.lru_cache(maxsize=None)
    def spec(self, spec: RobotSpec, frame: str, label: str, task: tuple[str, ...] = TASK_AXES,
             optimisation: str = "-O1", payload: bool = False, algorithm: str = "recursive",
             framing: str = "auto", stage_operations: int = STAGE_OPERATIONS,
             extra_tasks: tuple[tuple[str, ...], ...] = (), form: str = "auto") -> Generated:
        robot, options, package = self._generate(spec, frame, task, payload, algorithm, framing, stage_operations,
                                                 extra_tasks, form)
        folder = self.root / label
        library = self.root / f"{label}_build" / f"lib{package.name}.so"
        with self._holding(label):
            made = library.is_file() and all((folder / name).is_file() and (folder / name).read_text() == text
                                             for name, text in package.files.items())
            if not made:
                write_folder(folder, package.files)
                compile_shared(folder, package.name, library, "gcc", (*STRICT_FLAGS, optimisation))
        return Generated(robot, package, folder, GeneratedLibrary(library, package.manifest),
                         Reference.of(robot, options))

    @functools.lru_cache(maxsize=None)
    def _generate(self, spec: RobotSpec, frame: str, task: tuple[str, ...] = TASK_AXES, payload: bool = False,
                  algorithm: str = "recursive", framing: str = "auto",
                  stage_operations: int = STAGE_OPERATIONS, extra_tasks: tuple[tuple[str, ...], ...] = (),
                  form: str = "auto") -> tuple[LoadedRobot, GenerationOptions, Package]:
        robot = load_robot(spec)
        options = GenerationOptions(frame=frame, task=task, payload=payload, algorithm=algorithm, framing=framing,
                                    stage_operations=stage_operations, extra_tasks=extra_tasks,
                                    contacts=len(spec.contacts), form=form)
        key = hashlib.sha256(repr((spec, options)).encode()).hexdigest()[:20]
        stored = self.root / f"package_{key}.pickle"
        with self._holding(stored.stem):
            if stored.is_file():
                package = pickle.loads(stored.read_bytes())
            else:
                package = generate_package(robot, options, c_identifier(robot.chain.name))
                stored.write_bytes(pickle.dumps(package))
        return robot, options, package


#: Every function within this relative error of Pinocchio where cond(Ω) ≤ 1e6 (verify's own bound).
TOLERANCE = TOLERANCES["double"]


def assert_matches_pinocchio(g: Generated, samples: int, seed: int = 0):
    """Every function of ``g`` against Pinocchio at ``samples`` random poses: no failed call,
    at least half the poses well-conditioned, every error within :data:`TOLERANCE`."""
    from osc_codegen.verify import compare_with_reference

    result = compare_with_reference(g.library, g.reference, samples, seed=seed)
    assert result.samples - result.ill_conditioned >= samples // 2, result
    assert not result.failed_calls, result.failed_calls
    assert max(result.max_error.values()) <= TOLERANCE, result.max_error
    return result


def assert_law_gives_commanded_acceleration(g: Generated, samples: int, seed: int) -> None:
    """``NAME_osc``'s torque makes the plant's task acceleration the commanded one (every
    frame's, for several), with and without a posture torque, at ``samples`` random states;
    at least 80% of them well-conditioned."""
    import numpy as np

    rng = np.random.default_rng(seed)
    checked = 0
    for _ in range(samples):
        q = g.reference.random_configuration(rng)
        qd = rng.uniform(-2.0, 2.0, g.library.nv)
        ref = g.reference.values(q, qd)
        if np.linalg.cond(ref.omega) > 1e6:
            continue
        a_des = rng.normal(size=g.library.task_dim) * 3.0
        for tau0 in (np.zeros(g.library.nv), rng.normal(size=g.library.nv) * 20.0):
            rc, (tau,) = g.library.call("osc", q, qd, a_des, tau0)
            assert rc == 0
            achieved = ref.task_acceleration(tau)
            assert np.linalg.norm(achieved - a_des) <= 1e-8 * max(1.0, np.linalg.norm(a_des)), (q, achieved, a_des)
        checked += 1
    assert checked >= 0.8 * samples


def load_example(name: str):
    """examples/NAME.py as a module, registered under NAME before it runs: its dataclasses look
    their module up in ``sys.modules``."""
    import importlib.util
    import sys

    spec = importlib.util.spec_from_file_location(name, REPO / "examples" / f"{name}.py")
    example = sys.modules[spec.name] = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    return example


def example_loop(name: str, folder: Path):
    """A MuJoCo loop example (examples/NAME.py, with ``generate``) and its package, generated into
    ``folder`` with only the functions the example calls, compiled and loaded."""
    import osc_codegen

    example = load_example(name)
    return example, osc_codegen.load(example.generate(folder))


def example_mass(urdf: str) -> float:
    """An example URDF's total mass, as Pinocchio reads the file."""
    import pinocchio as pin

    from osc_codegen.examples import example_urdf

    return float(pin.computeTotalMass(pin.buildModelFromUrdf(str(example_urdf(urdf)))))


def example_measurements(loop) -> dict:
    """The measurements of an example_loop's own run (its LoopSettings as they are)."""
    example, robot = loop
    return example.simulate(robot, example.LoopSettings()).measurements()


def assert_rms_max_within(measured: dict, bounds: dict[str, tuple[float, float]]) -> None:
    """Each NAME's ``NAME_rms`` and ``NAME_max`` in a loop's measurements within ``bounds[NAME]``,
    (RMS, max)."""
    for name, (rms, peak) in bounds.items():
        assert measured[f"{name}_rms"] <= rms, (name, measured[f"{name}_rms"])
        assert measured[f"{name}_max"] <= peak, (name, measured[f"{name}_max"])
