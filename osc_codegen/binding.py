"""``osc_codegen.load(DIR)``: a generated folder, compiled and callable from Python.

The methods of :class:`Robot` are derived from the function catalogue (catalog.py):
one per generated function, named after it (``lambda_`` for ``lambda``), taking its
inputs in order with the catalogue's defaults. Compiling and calling is runtime.py's;
nothing here imports CasADi or Pinocchio.
"""

from __future__ import annotations

import inspect
import os
from pathlib import Path

import numpy as np

from . import arith
from .catalog import BY_KEY, FUNCTIONS, FunctionSpec
from .errors import OscError, UsageError
from .runtime import BUILD_FLAGS, NATIVE_FLAGS, GeneratedLibrary, build_library, read_manifest


def _failure(key: str, functions: dict, finite: bool = True, code: int = 1) -> str:
    """Why a call returned non-zero (``code``, the first robot's for a batch); ``finite``:
    whether every input was finite (the wrapper has them in hand, so it says which of the
    causes it was)."""
    if not finite:
        return "an input is not finite (NaN or infinite), so every output is NaN; give finite q, qd and the rest"
    if BY_KEY[key].check == "damped":
        return "the damping must be finite and > 0"
    if BY_KEY[key].check == "damped_stance" and code == 1:
        return ("the damping must be finite and > 0, and Omega's contact rows (not damped) safely positive "
                "definite: a contact frame at a singular pose (a stretched leg)")
    if code == 2:
        return ("the stance cannot balance the base: the contacts in stance (their weights, each finite and >= 0) "
                "leave a direction of the base's wrench unbalanced (two diagonal point feet, one foot, flight)")
    hint = f"; {key}_damped stays finite there" if f"{key}_damped" in functions else ""
    if hint and BY_KEY[key].check == "stance":
        hint += " unless a contact frame is at the singular pose (its rows are not damped)"
    return f"Omega = J M^-1 J^T is not safely positive definite at this q (a singular pose){hint}"


def _finite(inputs) -> bool:
    return all(np.all(np.isfinite(np.asarray(x, dtype=float))) for x in inputs)


class Robot:
    """The generated functions of one folder on numpy arrays. Vectors are 1-D arrays,
    matrices 2-D (``(TASK_DIM, TASK_DIM)``, ``(TASK_DIM, NV)``, ``(3, 3)``). A non-zero
    return code raises :class:`OscError`.

    A folder generated with ``--batch`` also takes many robots in one call: ``q`` of shape
    ``(count, NQ)`` calls the twin ``NAME_<key>_batch``, the other inputs are per robot
    (``(count, *shape)``) or one for all (a number for ``damping``), and every output comes
    back stacked (``(count, TASK_DIM, TASK_DIM)``, ...). A robot's failure raises
    :class:`OscError` naming the robots; :meth:`batch` returns the codes instead."""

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
        #: ``payload`` layout, in the tip frame whatever the task frame); zero until :meth:`set_payload`.
        self.payload: np.ndarray | None = np.zeros(self._payload_shape()) if self.manifest.get("payload") else None

    def set_payload(self, payload) -> None:
        """Mass, centre of mass (3) and inertia about it (Ixx Ixy Ixz Iyy Iyz Izz), tip frame;
        with several task frames, one column of ten per tip, ``(10, TIPS)``."""
        if self.payload is None:
            raise AttributeError(f"{self.name} was generated without --payload")
        array = np.asarray(payload, dtype=np.float64)
        shape = self._payload_shape()
        if array.shape != shape or not np.all(np.isfinite(array)):
            per = " per tip" if len(shape) > 1 else ""
            raise ValueError(f"payload must be 10 finite numbers{per} ({', '.join(self.manifest['payload'])}), "
                             f"shape {shape}")
        self.payload = array.copy()

    def _payload_shape(self) -> tuple[int, ...]:
        """``(10,)``, or ``(10, TIPS)`` with several task frames (the manifest's shape)."""
        entry = next(iter(self.manifest["functions"].values()))
        return tuple(next(a["shape"] for a in entry["arguments"] if a["name"] == "payload"))

    def from_mujoco(self, qpos, qvel) -> tuple[np.ndarray, np.ndarray]:
        """``(q, qd)`` of MuJoCo's ``data.qpos`` and ``data.qvel`` (a folder generated from an
        MJCF file; the manifest's ``mujoco`` entry says where each joint is): a hinge or slide
        copied, a quaternion reordered from MuJoCo's w x y z to x y z w, a free base's linear
        velocity rotated from world to base axes. Locked joints are left out."""
        layout = self._mujoco()
        qpos, qvel = (np.asarray(x, dtype=np.float64).reshape(-1) for x in (qpos, qvel))
        if (qpos.size, qvel.size) != (layout["nq"], layout["nv"]):
            raise ValueError(f"qpos and qvel must have MuJoCo's sizes {layout['nq']} and {layout['nv']}, "
                             f"got {qpos.size} and {qvel.size}")
        q, qd = np.empty(self.nq), np.empty(self.nv)
        for c in layout["coordinates"]:
            a, d, i, k = c["qposadr"], c["dofadr"], c["q"], c["v"]
            if c["map"] == "copy":
                q[i], qd[k] = qpos[a], qvel[d]
            elif c["map"] == "quaternion":
                q[i:i + 4], qd[k:k + 3] = qpos[[a + 1, a + 2, a + 3, a]], qvel[d:d + 3]
            else:  # free: v_base = Rᵀ v_world
                q[i:i + 3], q[i + 3:i + 7] = qpos[a:a + 3], qpos[[a + 4, a + 5, a + 6, a + 3]]
                qd[k:k + 3], qd[k + 3:k + 6] = _rotation(qpos[a + 3:a + 7]).T @ qvel[d:d + 3], qvel[d + 3:d + 6]
        return q, qd

    def to_mujoco(self, tau, q=None) -> np.ndarray:
        """A MuJoCo-sized generalized force (for ``data.qfrc_applied``) of the package's ``tau``:
        each joint's at its dof address, zeros on locked DOFs, and a free base's force rotated
        from base to world axes, for which its orientation is needed: pass the ``q`` that
        ``tau`` was computed at (from_mujoco's). Stateless: nothing is remembered between calls."""
        layout = self._mujoco()
        tau = np.asarray(tau, dtype=np.float64).reshape(-1)
        if tau.size != self.nv:
            raise ValueError(f"tau must have {self.nv} entries, got {tau.size}")
        qfrc = np.zeros(layout["nv"])
        for c in layout["coordinates"]:
            d, k = c["dofadr"], c["v"]
            if c["map"] != "free":
                width = 3 if c["map"] == "quaternion" else 1
                qfrc[d:d + width] = tau[k:k + width]
                continue
            if q is None:
                raise TypeError(f"{self.name} has a floating base: to_mujoco(tau, q) needs the q that tau was "
                                "computed at, to turn the base's force into world axes")
            quaternion = np.asarray(q, dtype=np.float64).reshape(-1)[c["q"] + 3:c["q"] + 7]
            w_first = quaternion[[3, 0, 1, 2]]
            qfrc[d:d + 3], qfrc[d + 3:d + 6] = _rotation(w_first) @ tau[k:k + 3], tau[k + 3:k + 6]
        return qfrc

    def _mujoco(self) -> dict:
        layout = self.manifest.get("mujoco")
        if layout is None:
            raise UsageError(f"{self.name} was not generated from an MJCF file's own joints (its manifest has "
                             "no 'mujoco' entry): there is no MuJoCo state to map")
        return layout

    def __repr__(self) -> str:
        return f"<osc_codegen.Robot {self.name}: {self.nv} joints, task {','.join(self.task)} ({self.frame})>"

    def call(self, key: str, *inputs) -> tuple[np.ndarray, ...]:
        """``NAME_<key>`` on ``inputs`` (shapes checked against the manifest); its outputs."""
        entry, arguments, inputs = self._arguments(key, inputs)
        if np.ndim(inputs[0]) == len(arguments[0]["shape"]) + 1:  # q of shape (count, NQ): many robots
            codes, outputs = self._batch(key, entry, arguments, inputs)
            failed = np.flatnonzero(codes)
            if failed.size:
                shown = ", ".join(str(k) for k in failed[:20])
                shown += f" and {failed.size - 20} more" if failed.size > 20 else ""
                first = [np.asarray(x)[failed[0]] if np.ndim(x) == len(a["shape"]) + 1 else x
                         for x, a in zip(inputs, arguments)]  # the first failed robot's own inputs
                raise OscError(f"{entry['batch_symbol']}: robot(s) {shown} of {codes.size} returned non-zero codes "
                               f"(robot {failed[0]}: code {codes[failed[0]]}): "
                               f"{_failure(key, self.manifest['functions'], _finite(first), codes[failed[0]])}")
            return outputs
        checked = [self._checked(key, a, value) for a, value in zip(arguments, inputs)]
        rc, outputs = self._library.call(key, *checked)
        if rc != 0:
            raise OscError(f"{entry['symbol']} returned {rc}: "
                           f"{_failure(key, self.manifest['functions'], _finite(checked), rc)}")
        return tuple(outputs)

    def batch(self, key: str, *inputs) -> tuple[np.ndarray, tuple[np.ndarray, ...]]:
        """``NAME_<key>_batch`` (a folder generated with ``--batch``) on ``count`` robots, without
        raising on a robot's failure: ``q`` of shape ``(count, NQ)``, every other input either
        per robot (``(count, *shape)``) or one for all (its own shape, a number for ``damping``),
        and the object's payload for all. Returns each robot's return code (0: success; a
        failed robot's outputs are NaN) and the outputs stacked, ``(count, *shape)`` each."""
        return self._batch(key, *self._arguments(key, inputs))

    def _arguments(self, key: str, inputs: tuple) -> tuple[dict, list[dict], tuple]:
        """The manifest's entry for ``key``, its inputs, and ``inputs`` with the payload set on
        this object where the caller left it out; a clear error for an unknown key or count."""
        entry = self.manifest["functions"].get(key)
        if entry is None:
            raise AttributeError(f"{self.name} has no function {key} (it has {', '.join(self.manifest['functions'])})")
        arguments = [a for a in entry["arguments"] if a["direction"] == "in"]
        if self.payload is not None and len(inputs) == len(arguments) - 1:
            inputs = (inputs[0], self.payload, *inputs[1:])  # the payload set on this object
        if len(inputs) != len(arguments):
            names = ", ".join(a["name"] for a in arguments)
            raise TypeError(f"{key}({names}) takes {len(arguments)} arguments, got {len(inputs)}")
        return entry, arguments, inputs

    def _batch(self, key: str, entry: dict, arguments: list[dict], inputs) -> tuple[np.ndarray, tuple[np.ndarray, ...]]:
        """Every input as ``(count, *shape)`` (one for all broadcast), through ``NAME_<key>_batch``."""
        if "batch_symbol" not in entry:
            raise UsageError(f"{self.name}_{key}: q of shape {np.shape(inputs[0])} asks for many robots at once, "
                             "and the folder was generated without --batch")
        first = np.shape(inputs[0])
        if len(first) != len(arguments[0]["shape"]) + 1:
            raise ValueError(f"{key}: {arguments[0]['name']} must have shape (count, "
                             f"{', '.join(map(str, arguments[0]['shape']))}) for many robots, got {first}")
        count = first[0]
        stacked = []
        for a, value in zip(arguments, inputs):
            shape = tuple(a["shape"])
            array = np.asarray(value, dtype=np.float64)
            if array.shape == shape:  # one value for every robot
                array = np.broadcast_to(array, (count, *shape))
            elif array.shape != (count, *shape):
                raise ValueError(f"{key}: {a['name']} must have shape {shape} or {(count, *shape)}, got {array.shape}")
            stacked.append(array)
        codes, outputs = self._library.call_batch(key, count, *stacked)
        return codes, tuple(outputs)

    def _zeros(self, key: str, name: str) -> np.ndarray:
        """Zeros of the shape the manifest gives argument ``name`` of ``key``."""
        entry = self.manifest["functions"][key]
        return np.zeros(next(a["shape"] for a in entry["arguments"] if a["name"] == name))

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


def _rotation(quaternion_wxyz) -> np.ndarray:
    """The rotation of a quaternion in MuJoCo's order (w, x, y, z), normalised."""
    w, x, y, z = (float(v) for v in np.asarray(quaternion_wxyz, dtype=np.float64) / np.linalg.norm(quaternion_wxyz))
    return np.array(arith.quaternion_rotation(x, y, z, w))


def _method(spec: FunctionSpec):
    """``Robot.<spec.method>``: the catalogue entry's inputs (a runtime payload is the
    object's, so it is not among them) with their defaults; one output is returned as an
    array, several as a tuple."""
    inputs = [a for a in spec.inputs if a.name != "payload"]
    signature = inspect.Signature(
        [inspect.Parameter("self", inspect.Parameter.POSITIONAL_OR_KEYWORD)]
        + [inspect.Parameter(a.name, inspect.Parameter.POSITIONAL_OR_KEYWORD,
                             default=inspect.Parameter.empty if a.default is None
                             else None if a.default == "zeros" else a.default) for a in inputs])

    def method(self: Robot, *args, **kwargs):
        bound = signature.bind(self, *args, **kwargs)
        bound.apply_defaults()
        values = [self._zeros(spec.key, a.name) if a.default == "zeros" and bound.arguments[a.name] is None
                  else bound.arguments[a.name] for a in inputs]
        outputs = self.call(spec.key, *values)
        return outputs[0] if len(outputs) == 1 else outputs

    method.__name__ = method.__qualname__ = spec.method
    method.__signature__ = signature
    outputs = ", ".join(a.name for a in spec.outputs)
    method.__doc__ = f"{spec.summary} [{spec.equations}]. Returns {outputs}; raises OscError on a non-zero code. " \
        "With q of shape (count, NQ) (a --batch folder): count robots at once, every output stacked."
    return method


for _spec in FUNCTIONS:
    setattr(Robot, _spec.method, _method(_spec))
del _spec


def load(folder: str | os.PathLike, compiler: str | None = None, native: bool = False) -> Robot:
    """Compile (or reuse the cached build of) a generated folder and return its functions.

    ``native=True`` builds with ``-O3 -march=native``: for this processor only, and what
    makes a ``--batch`` folder's twins as wide as its vectors (the default build targets any
    machine of the architecture: 16-byte vectors on x86-64)."""
    folder = Path(folder).resolve()
    manifest = read_manifest(folder)
    flags = NATIVE_FLAGS if native else BUILD_FLAGS
    return Robot(GeneratedLibrary(build_library(folder, manifest, compiler, flags), manifest))
