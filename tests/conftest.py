"""Shared fixtures: each robot is generated and compiled once per test run."""

from __future__ import annotations

import functools
from dataclasses import dataclass
from pathlib import Path

import pytest

from osc_codegen.examples import EXAMPLES
from osc_codegen.functions import TASK_AXES, GenerationOptions, parse_task
from osc_codegen.model import LoadedRobot, RobotSpec, c_identifier, load_robot
from osc_codegen.output import write_folder
from osc_codegen.reference import Reference
from osc_codegen.render import Package, generate_package
from osc_codegen.split import STAGE_OPERATIONS
from osc_codegen.verify import GeneratedLibrary, compile_shared

REPO = Path(__file__).resolve().parent.parent
ROBOTS = ("panda", "ur5")  # the core issue's pair: every check runs on them
STAGED = "panda_staged"  # Panda cut into stages of 1000 operations: the C checks run on it too
FRAMES = ("world", "local")


@dataclass(frozen=True)
class Generated:
    robot: LoadedRobot
    package: Package
    folder: Path
    library: GeneratedLibrary
    reference: Reference


class Generator:
    """Generates, writes and compiles (with gcc, strict flags) a robot once per run."""

    def __init__(self, root: Path):
        self.root = root

    @functools.lru_cache(maxsize=None)
    def example(self, robot: str, frame: str = "world", optimisation: str = "-O2") -> Generated:
        if robot == STAGED:  # Panda with every long function cut into stages (split.py)
            return self.spec(EXAMPLES["panda"].spec(), frame, f"{robot}_{frame}", optimisation=optimisation,
                             stage_operations=1000)
        example = EXAMPLES[robot]
        return self.spec(example.spec(), frame, f"{robot}_{frame}", parse_task(example.task), optimisation)

    @functools.lru_cache(maxsize=None)
    def spec(self, spec: RobotSpec, frame: str, label: str, task: tuple[str, ...] = TASK_AXES,
             optimisation: str = "-O2", payload: bool = False, algorithm: str = "recursive",
             frames: str = "auto", stage_operations: int = STAGE_OPERATIONS) -> Generated:
        robot = load_robot(spec)
        options = GenerationOptions(frame=frame, task=task, payload=payload, algorithm=algorithm, frames=frames,
                                    stage_operations=stage_operations)
        name = c_identifier(robot.chain.name)
        package = generate_package(robot, options, name)
        folder = self.root / label
        write_folder(folder, package.files)
        library = GeneratedLibrary(compile_shared(folder, name, self.root / f"{label}_build", "gcc",
                                                  optimisation=optimisation), package.manifest)
        return Generated(robot, package, folder, library, Reference.of(robot, options))


#: The issues' bound: every function within this relative error of Pinocchio where cond(Ω) ≤ 1e6.
TOLERANCE = 1e-9


def assert_matches_pinocchio(g: Generated, samples: int, seed: int = 0):
    """Every function of ``g`` against Pinocchio at ``samples`` random poses: no failed call,
    at least half the poses well-conditioned, every error within :data:`TOLERANCE`."""
    from osc_codegen.verify import compare_with_pinocchio

    result = compare_with_pinocchio(g.library, g.reference, samples, seed=seed)
    assert result.samples - result.ill_conditioned >= samples // 2, result
    assert not result.failed_calls, result.failed_calls
    assert max(result.max_error.values()) <= TOLERANCE, result.max_error
    return result


@pytest.fixture(scope="session")
def generator(tmp_path_factory) -> Generator:
    return Generator(tmp_path_factory.mktemp("generated"))


@pytest.fixture(scope="session", autouse=True)
def binding_cache(tmp_path_factory) -> Path:
    """The binding's build cache, kept out of the user's ~/.cache during the tests."""
    import os

    cache = tmp_path_factory.mktemp("binding_cache")
    previous = os.environ.get("OSC_CODEGEN_CACHE")
    os.environ["OSC_CODEGEN_CACHE"] = str(cache)
    yield cache
    if previous is None:
        del os.environ["OSC_CODEGEN_CACHE"]
    else:
        os.environ["OSC_CODEGEN_CACHE"] = previous
