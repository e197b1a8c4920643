"""``osc_codegen.load(DIR)``: a generated folder, compiled and callable from Python.

The folder is compiled once with the system C compiler (``$CC``, else ``cc``) into
a shared library kept in the user's cache directory (``$OSC_CODEGEN_CACHE``, else
``$XDG_CACHE_HOME/osc-codegen``, else ``~/.cache/osc-codegen``), never inside the
folder. The library's name is a hash of the C source, the header, the compiler
and its flags, so an edited or regenerated folder is rebuilt and an unchanged one
is reused.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np

from .verify import STRICT_FLAGS, CompileError, GeneratedLibrary

#: The flags of the cached build (the strict set, optimised).
BUILD_FLAGS = (*STRICT_FLAGS, "-O2", "-fPIC", "-shared")


class OscError(RuntimeError):
    """A generated function returned a non-zero code (a singular pose, a bad damping)."""


def cache_directory() -> Path:
    """Where compiled folders are kept."""
    if os.environ.get("OSC_CODEGEN_CACHE"):
        return Path(os.environ["OSC_CODEGEN_CACHE"])
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "osc-codegen"


def read_manifest(folder: Path) -> dict:
    """The folder's manifest ``NAME.json``; a clear error where there is none."""
    folder = Path(folder)
    if not folder.is_dir():
        raise FileNotFoundError(f"{folder}: no such folder")
    candidates = []
    for path in sorted(folder.glob("*.json")):
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
        except ValueError:
            continue
        if isinstance(data, dict) and "functions" in data and "name" in data:
            candidates.append(data)
    if len(candidates) != 1:
        raise FileNotFoundError(f"{folder}: expected one osc-codegen manifest NAME.json, found {len(candidates)}")
    manifest = candidates[0]
    if not (folder / f"{manifest['name']}.c").is_file():
        raise FileNotFoundError(f"{folder}: the manifest names {manifest['name']}.c, which is missing")
    return manifest


def build_library(folder: Path, manifest: dict, compiler: str | None = None) -> Path:
    """The cached shared library for ``folder`` (compiled now if it is not cached yet)."""
    compiler = compiler or os.environ.get("CC") or "cc"
    name = manifest["name"]
    key = hashlib.sha256()
    for part in (f"{name}.c", f"{name}.h"):
        key.update((Path(folder) / part).read_bytes())
    key.update(_compiler_identity(compiler).encode())
    key.update(" ".join(BUILD_FLAGS).encode())
    library = cache_directory() / f"lib{name}-{key.hexdigest()[:16]}.so"
    if library.is_file():
        return library
    library.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=library.parent) as scratch:
        built = Path(scratch) / library.name
        command = [compiler, *BUILD_FLAGS, "-I", str(folder), str(Path(folder) / f"{name}.c"), "-o", str(built), "-lm"]
        done = subprocess.run(command, capture_output=True, text=True)
        if done.returncode != 0:
            raise CompileError(f"{' '.join(command)}\n{done.stdout}{done.stderr}")
        os.replace(built, library)  # atomic: a concurrent load sees the old state or the whole file
    return library


def _compiler_identity(compiler: str) -> str:
    path = shutil.which(compiler)
    if path is None:
        raise CompileError(f"no C compiler '{compiler}' on PATH (set $CC)")
    done = subprocess.run([path, "--version"], capture_output=True, text=True)
    return path + "\n" + done.stdout


def _failure(key: str, functions: dict) -> str:
    if key.endswith("_damped"):
        return "the damping must be finite and > 0, and q finite"
    hint = f"; {key}_damped stays finite there" if f"{key}_damped" in functions else ""
    return f"Omega = J M^-1 J^T is not safely positive definite at this q (a singular pose, or q not finite){hint}"


class Robot:
    """The generated functions of one folder on numpy arrays. Vectors are 1-D arrays,
    matrices 2-D (``(TASK_DIM, TASK_DIM)``, ``(TASK_DIM, NV)``, ``(3, 3)``). A non-zero
    return code raises :class:`OscError`."""

    def __init__(self, library: GeneratedLibrary):
        self._library = library
        self.manifest = library.manifest
        self.name: str = library.name
        self.nq: int = library.nq
        self.nv: int = library.nv
        self.task_dim: int = library.task_dim
        self.joints: tuple[str, ...] = tuple(self.manifest["joints"])
        self.task: tuple[str, ...] = tuple(self.manifest["task"])
        self.frame: str = self.manifest["frame"]
        #: With ``--payload``: the tip payload every call passes (the manifest's
        #: ``payload`` layout, in the task frame); zero until :meth:`set_payload`.
        self.payload: np.ndarray | None = np.zeros(10) if self.manifest.get("payload") else None

    def set_payload(self, payload) -> None:
        """Mass, centre of mass (3) and inertia about it (Ixx Ixy Ixz Iyy Iyz Izz), tip frame."""
        if self.payload is None:
            raise AttributeError(f"{self.name} was generated without --payload")
        array = np.asarray(payload, dtype=np.float64)
        if array.shape != (10,) or not np.all(np.isfinite(array)):
            raise ValueError(f"payload must be 10 finite numbers ({', '.join(self.manifest['payload'])})")
        self.payload = array.copy()

    def __repr__(self) -> str:
        return f"<osc_codegen.Robot {self.name}: {self.nv} joints, task {','.join(self.task)} ({self.frame})>"

    def call(self, key: str, *inputs) -> tuple[np.ndarray, ...]:
        """``NAME_<key>`` on ``inputs`` (shapes checked against the manifest); its outputs."""
        entry = self.manifest["functions"].get(key)
        if entry is None:
            raise AttributeError(f"{self.name} has no function {key} (it has {', '.join(self.manifest['functions'])})")
        arguments = [a for a in entry["arguments"] if a["direction"] == "in"]
        if self.payload is not None and len(inputs) == len(arguments) - 1:
            inputs = (inputs[0], self.payload, *inputs[1:])  # the payload set on this object
        if len(inputs) != len(arguments):
            names = ", ".join(a["name"] for a in arguments)
            raise TypeError(f"{key}({names}) takes {len(arguments)} arguments, got {len(inputs)}")
        checked = [self._checked(key, a, value) for a, value in zip(arguments, inputs)]
        rc, outputs = self._library.call(key, *checked)
        if rc != 0:
            raise OscError(f"{entry['symbol']} returned {rc}: {_failure(key, self.manifest['functions'])}")
        return tuple(outputs)

    @staticmethod
    def _checked(key: str, argument: dict, value):
        if argument["shape"] == []:
            if np.ndim(value) != 0:
                raise ValueError(f"{key}: {argument['name']} is a number, got shape {np.shape(value)}")
            return float(value)
        array = np.asarray(value, dtype=np.float64)
        if list(array.shape) != argument["shape"]:
            raise ValueError(f"{key}: {argument['name']} must have shape {tuple(argument['shape'])}, "
                             f"got {array.shape}")
        return array

    def _one(self, key: str, *inputs) -> np.ndarray:
        return self.call(key, *inputs)[0]

    def lambda_(self, q) -> np.ndarray:
        """Λ(q), ``(TASK_DIM, TASK_DIM)``."""
        return self._one("lambda", q)

    def coriolis(self, q, qd) -> np.ndarray:
        """μ(q, q̇)."""
        return self._one("coriolis", q, qd)

    def gravity(self, q) -> np.ndarray:
        """p(q)."""
        return self._one("gravity", q)

    def jtf(self, q, f) -> np.ndarray:
        """τ = Jᵀ f."""
        return self._one("jtf", q, f)

    def dynamics(self, q, qd) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(Λ, μ, p)`` in one call."""
        return self.call("dynamics", q, qd)

    def omega(self, q) -> np.ndarray:
        """Ω(q) = J M⁻¹ Jᵀ."""
        return self._one("omega", q)

    def lambda_damped(self, q, damping: float) -> np.ndarray:
        """``(Ω + damping·1)⁻¹``."""
        return self._one("lambda_damped", q, damping)

    def dynamics_damped(self, q, qd, damping: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Damped ``(Λ, μ, p)``."""
        return self.call("dynamics_damped", q, qd, damping)

    def osc(self, q, qd, a_des, tau0=None) -> np.ndarray:
        """The law ``Jᵀ (Λ a_des + μ + p) + (1 − Jᵀ J̄ᵀ) τ₀`` (``τ₀ = 0`` where not given)."""
        return self._one("osc", q, qd, a_des, np.zeros(self.nv) if tau0 is None else tau0)

    def osc_damped(self, q, qd, a_des, tau0=None, damping: float = 1e-4) -> np.ndarray:
        """The law with ``Ω + damping·1``."""
        return self._one("osc_damped", q, qd, a_des, np.zeros(self.nv) if tau0 is None else tau0, damping)

    def pose(self, q) -> tuple[np.ndarray, np.ndarray]:
        """The tip's position ``(3,)`` and rotation ``(3, 3)`` (root ← tip)."""
        return self.call("pose", q)

    def jacobian(self, q) -> np.ndarray:
        """J(q), ``(TASK_DIM, NV)``, in the task frame."""
        return self._one("jacobian", q)

    def bias_acceleration(self, q, qd) -> np.ndarray:
        """J̇ q̇ in the task frame."""
        return self._one("bias_acceleration", q, qd)

    def joint_gravity(self, q) -> np.ndarray:
        """g(q), the joint torques that hold the robot against gravity."""
        return self._one("joint_gravity", q)


def load(folder: str | os.PathLike, compiler: str | None = None) -> Robot:
    """Compile (or reuse the cached build of) a generated folder and return its functions."""
    folder = Path(folder).resolve()
    manifest = read_manifest(folder)
    return Robot(GeneratedLibrary(build_library(folder, manifest, compiler), manifest))
