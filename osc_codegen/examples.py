"""The reference robots, from the ``example-robot-data`` package on PyPI.

Version 6.0.0 ships the URDFs under its install prefix but no Python loader, so
the files are found through the installed distribution's file list.
"""

from __future__ import annotations

import importlib.metadata
from dataclasses import dataclass
from pathlib import Path

from .model import ModelError, RobotSpec


@dataclass(frozen=True)
class Example:
    """A robot of example-robot-data with the options the README shows for it."""

    urdf: str  # path inside the package's robots/ folder
    tip: str
    locks: tuple[str, ...] = ()

    def spec(self) -> RobotSpec:
        return RobotSpec(urdf=example_urdf(self.urdf), tip=self.tip, locks=tuple((j, None) for j in self.locks))


#: The robots whose generated code is checked into generated/ (golden files).
EXAMPLES: dict[str, Example] = {
    "panda": Example("panda_description/urdf/panda.urdf", "panda_hand_tcp",
                     ("panda_finger_joint1", "panda_finger_joint2")),
    "ur5": Example("ur_description/urdf/ur5_robot.urdf", "tool0"),
}


def example_urdf(relative: str) -> Path:
    """The installed file ``robots/<relative>`` of example-robot-data."""
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError as err:
        raise ModelError("example-robot-data is not installed (pip install example-robot-data)") from err
    suffix = "/robots/" + relative
    for f in dist.files or ():
        if str(f).replace("\\", "/").endswith(suffix):
            return Path(dist.locate_file(f))
    raise ModelError(f"example-robot-data {dist.version} has no file robots/{relative}")
