"""Load, compile and call a generated folder: numpy and the C compiler, nothing of the generator.

A controller's Python process that only calls generated code imports this module
(through :func:`osc_codegen.load`), never CasADi or Pinocchio. The folder is
compiled once with the system C compiler (``$CC``, else ``cc``) into a shared
library kept in the user's cache directory (``$OSC_CODEGEN_CACHE``, else
``$XDG_CACHE_HOME/osc-codegen``, else ``~/.cache/osc-codegen``), never inside the
folder. The library's name is a hash of the C source, the header, the compiler and
its flags (and, for a ``-march=native`` build, the processor), so an edited or
regenerated folder is rebuilt and an unchanged one is reused.
"""

from __future__ import annotations

import ctypes
import hashlib
import json
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np

from .errors import CompileError, FolderError, UsageError

#: The flags the generated C must be clean under, with either compiler.
STRICT_FLAGS = ("-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic")
#: The flags of the cached build: the strict set, optimised.
BUILD_FLAGS = (*STRICT_FLAGS, "-O2")
#: The flags of ``load(..., native=True)``: for this machine's instruction set (the batch
#: twins' vector width follows it), optimised further.
NATIVE_FLAGS = (*STRICT_FLAGS, "-O3", "-march=native")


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
        raise FolderError(f"{folder}: no such folder")
    candidates = []
    for path in sorted(folder.glob("*.json")):
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
        except ValueError:
            continue
        if isinstance(data, dict) and "functions" in data and "name" in data:
            candidates.append(data)
    if len(candidates) != 1:
        raise FolderError(f"{folder}: expected one osc-codegen manifest NAME.json, found {len(candidates)}")
    manifest = candidates[0]
    if not (folder / f"{manifest['name']}.c").is_file():
        raise FolderError(f"{folder}: the manifest names {manifest['name']}.c, which is missing")
    return manifest


def compile_shared(folder: Path, name: str, library: Path, compiler: str = "cc",
                   flags: tuple[str, ...] = BUILD_FLAGS) -> Path:
    """Compile ``folder/NAME.c`` into the shared library ``library``, written atomically
    (a concurrent reader sees the old file or the whole new one). The one compile routine
    of the package: the binding's cache, ``verify`` and the tests all use it."""
    folder, library = Path(folder), Path(library)
    library.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=library.parent) as scratch:
        built = Path(scratch) / library.name
        command = [compiler, *flags, "-fPIC", "-shared", "-I", str(folder), str(folder / f"{name}.c"),
                   "-o", str(built), "-lm"]
        try:
            done = subprocess.run(command, capture_output=True, text=True)
        except FileNotFoundError as err:
            raise CompileError(f"no C compiler '{compiler}' on PATH (set $CC)") from err
        if done.returncode != 0:
            raise CompileError(f"{' '.join(command)}\n{done.stdout}{done.stderr}")
        os.replace(built, library)
    return library


def build_library(folder: Path, manifest: dict, compiler: str | None = None,
                  flags: tuple[str, ...] = BUILD_FLAGS) -> Path:
    """The cached shared library for ``folder`` (compiled now if it is not cached yet)."""
    compiler = compiler or os.environ.get("CC") or "cc"
    name = manifest["name"]
    key = hashlib.sha256()
    for part in (f"{name}.c", f"{name}.h"):
        key.update((Path(folder) / part).read_bytes())
    key.update(_compiler_identity(compiler).encode())
    key.update(" ".join(flags).encode())
    if any(flag.startswith(("-march=native", "-mcpu=native", "-mtune=native")) for flag in flags):
        key.update(_host_identity().encode())  # a cache shared between machines keeps one build per CPU
    library = cache_directory() / f"lib{name}-{key.hexdigest()[:16]}.so"
    if library.is_file():
        return library
    return compile_shared(Path(folder), name, library, compiler, flags)


def _compiler_identity(compiler: str) -> str:
    path = shutil.which(compiler)
    if path is None:
        raise CompileError(f"no C compiler '{compiler}' on PATH (set $CC)")
    done = subprocess.run([path, "--version"], capture_output=True, text=True)
    return path + "\n" + done.stdout


def _host_identity() -> str:
    """This machine's processor, as far as -march=native can see it: its model and feature flags."""
    import platform

    lines = []
    try:
        with open("/proc/cpuinfo", encoding="utf-8", errors="replace") as cpuinfo:
            for line in cpuinfo:
                if line.startswith(("model name", "flags", "Features", "CPU part")):
                    lines.append(line.strip())
                if not line.strip() and lines:
                    break  # the first processor describes them all
    except OSError:
        pass
    return "\n".join([platform.machine(), platform.processor(), *lines])


class GeneratedLibrary:
    """The generated functions of one folder, called through ctypes on numpy arrays."""

    def __init__(self, library: Path, manifest: dict):
        self.manifest = manifest
        self.name = manifest["name"]
        self.nq, self.nv, self.task_dim = manifest["nq"], manifest["nv"], manifest["task_dim"]
        self._lib = ctypes.CDLL(str(library))
        single = manifest.get("real") == "float"
        self._scalar = ctypes.c_float if single else ctypes.c_double
        self._pointer = ctypes.POINTER(self._scalar)
        self._dtype = np.float32 if single else np.float64
        self._functions = {}
        self._twins = {}
        #: Each function's input names, in call order (as verify.TracedFunctions has them).
        self.inputs = {key: [a["name"] for a in entry["arguments"] if a["direction"] == "in"]
                       for key, entry in manifest["functions"].items()}
        for key, entry in manifest["functions"].items():
            f = getattr(self._lib, entry["symbol"])
            f.restype = ctypes.c_int
            f.argtypes = [self._scalar if a["shape"] == [] else self._pointer for a in entry["arguments"]]
            self._functions[key] = (f, entry["arguments"])
            if "batch_symbol" in entry:  # --batch: long NAME_key_batch(long count, arrays..., int *status)
                twin = getattr(self._lib, entry["batch_symbol"])
                twin.restype = ctypes.c_long
                twin.argtypes = [ctypes.c_long] + [self._pointer] * len(entry["arguments"]) \
                    + [ctypes.POINTER(ctypes.c_int)]
                self._twins[key] = twin

    def call(self, key: str, *inputs: np.ndarray) -> tuple[int, list[np.ndarray]]:
        """Call ``NAME_<key>``; returns the return code and the outputs, shaped as the manifest says."""
        f, arguments = self._functions[key]
        ins = [a for a in arguments if a["direction"] == "in"]
        outs = [a for a in arguments if a["direction"] == "out"]
        if len(inputs) != len(ins):
            raise TypeError(f"{key} takes {len(ins)} arrays, got {len(inputs)}")
        c_args = []
        for value, a in zip(inputs, ins):
            if a["shape"] == []:
                c_args.append(float(value))
                continue
            array = np.ascontiguousarray(value, dtype=self._dtype).reshape(-1)
            if array.size != int(np.prod(a["shape"])):
                raise ValueError(f"{key}: {a['name']} needs {int(np.prod(a['shape']))} entries, got {array.size}")
            c_args.append(array)
        results = [np.full(int(np.prod(a["shape"])), -12345.0, dtype=self._dtype) for a in outs]
        rc = f(*[x if isinstance(x, float) else x.ctypes.data_as(self._pointer) for x in c_args + results])
        shaped = [r.astype(np.float64).reshape(a["shape"], order="F") for r, a in zip(results, outs)]
        return rc, shaped

    def call_batch(self, key: str, count: int, *inputs: np.ndarray) -> tuple[np.ndarray, list[np.ndarray]]:
        """Call ``NAME_<key>_batch`` on ``count`` robots: each input of shape ``(count, *shape)``
        (``(count,)`` for a scalar argument). Returns the ``count`` return codes and the outputs,
        each of shape ``(count, *shape)``."""
        twin = self._twins.get(key)
        if twin is None:
            raise UsageError(f"{self.name}_{key}_batch: the folder was generated without --batch")
        _, arguments = self._functions[key]
        ins = [a for a in arguments if a["direction"] == "in"]
        outs = [a for a in arguments if a["direction"] == "out"]
        if len(inputs) != len(ins):
            raise TypeError(f"{key} takes {len(ins)} arrays, got {len(inputs)}")
        count = int(count)
        c_args = [_blocks(value, a, count, self._dtype, key) for value, a in zip(inputs, ins)]
        results = [np.full((count, int(np.prod(a["shape"], dtype=int))), -12345.0, dtype=self._dtype) for a in outs]
        codes = np.full(count, -1, dtype=np.intc)
        twin(count, *[x.ctypes.data_as(self._pointer) for x in c_args + results],
             codes.ctypes.data_as(ctypes.POINTER(ctypes.c_int)))
        shaped = [_unblocked(r, a["shape"], count) for r, a in zip(results, outs)]
        return codes, shaped


def _blocks(value, argument: dict, count: int, dtype, key: str) -> np.ndarray:
    """``value`` of shape ``(count, *shape)`` as ``count`` contiguous blocks, each column-major."""
    shape = tuple(argument["shape"])
    array = np.asarray(value, dtype=dtype)
    if array.shape != (count, *shape):
        raise ValueError(f"{key}: {argument['name']} must have shape {(count, *shape)}, got {array.shape}")
    # Reversing a block's axes and reading it row-major reads it column-major.
    return np.ascontiguousarray(array.transpose(0, *range(array.ndim - 1, 0, -1))).reshape(
        count, int(np.prod(shape, dtype=int)))


def _unblocked(blocks: np.ndarray, shape: list[int], count: int) -> np.ndarray:
    """``count`` column-major blocks as an array of shape ``(count, *shape)`` (float64)."""
    reversed_shape = tuple(reversed(shape))
    array = blocks.astype(np.float64).reshape(count, *reversed_shape)
    return np.ascontiguousarray(array.transpose(0, *range(array.ndim - 1, 0, -1)))
