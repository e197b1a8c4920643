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
from osc_codegen.verify import GeneratedLibrary, compile_shared

REPO = Path(__file__).resolve().parent.parent
ROBOTS = ("panda", "ur5")  # the core issue's pair: every check runs on them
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
        example = EXAMPLES[robot]
        return self.spec(example.spec(), frame, f"{robot}_{frame}", parse_task(example.task), optimisation)

    @functools.lru_cache(maxsize=None)
    def spec(self, spec: RobotSpec, frame: str, label: str, task: tuple[str, ...] = TASK_AXES,
             optimisation: str = "-O2", payload: bool = False, algorithm: str = "recursive",
             frames: str = "auto") -> Generated:
        robot = load_robot(spec)
        options = GenerationOptions(frame=frame, task=task, payload=payload, algorithm=algorithm, frames=frames)
        name = c_identifier(robot.chain.name)
        package = generate_package(robot, options, name)
        folder = self.root / label
        write_folder(folder, package.files)
        library = GeneratedLibrary(compile_shared(folder, name, self.root / f"{label}_build", "gcc",
                                                  optimisation=optimisation), package.manifest)
        return Generated(robot, package, folder, library, Reference.of(robot, options))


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
