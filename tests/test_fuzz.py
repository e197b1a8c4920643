"""Random mutations of the shipped robots: each must either generate a complete
package whose numbers match Pinocchio's model of the same file, or be refused with a short
message of ours and nothing written; never a traceback, a leak of the C++ parsers' output,
a signal, a hang or a partial folder.

The mutations are seeded: ``OSC_FUZZ_SEED`` picks the seed (default 16, printed with the
outcome), ``OSC_FUZZ_CASES`` the number of cases per class (default 30; ten classes). A
failure names its seed, class and mutation: add it to ``fuzz_corpus/corpus.json`` (the cases
that once failed, replayed by :func:`test_corpus_case`) when it is fixed.

Every case is loaded (``load_robot``, then the dynamics checks the generator runs first);
a refused case is run through the command line too (one line, exit 1, no folder); of the
cases that load, a sample of 20 has its CasADi functions evaluated against Pinocchio at 5
poses, 6 of those are generated through the command line and 3 of those compiled.
"""

from __future__ import annotations

import contextlib
import json
import os
import random
import re
import signal
import subprocess
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from osc_codegen.catalog import GenerationOptions
from osc_codegen.cli import main
from osc_codegen.errors import ModelError
from osc_codegen.examples import EXAMPLES
from osc_codegen.functions import build_functions
from osc_codegen.model import RobotSpec, load_robot
from osc_codegen.model_checks import check_dynamics
from osc_codegen.reference import Reference
from osc_codegen.runtime import STRICT_FLAGS

SEED = int(os.environ.get("OSC_FUZZ_SEED", "16"))
CASES_PER_CLASS = int(os.environ.get("OSC_FUZZ_CASES", "30"))
CORPUS = Path(__file__).parent / "fuzz_corpus" / "corpus.json"

SAMPLED = 20  # generating mutants whose functions are evaluated against Pinocchio
POSES = 5
GENERATED = 6  # of those, generated through the command line (a complete folder)
COMPILED = 3  # of those, compiled with the strict flags
TOLERANCE = 1e-9  # relative error where cond(Omega) <= 1e6, as in test_against_pinocchio
CASE_SECONDS = 60  # a case that runs longer hangs

ROBOTS = ("panda", "ur5", "kinova")
CHECKED_FUNCTIONS = ("pose", "jacobian", "omega", "dynamics", "joint_gravity")


def _robot_args(robot: str) -> list[str]:
    example = EXAMPLES[robot]
    return ["--tip", example.tip] + (["--lock", *example.locks] if example.locks else [])


def _spec(robot: str, path: Path) -> RobotSpec:
    example = EXAMPLES[robot]
    return RobotSpec(path, example.tip, tuple((j, None) for j in example.locks))


_TEXTS: dict[str, str] = {}


def _text(robot: str) -> str:
    if robot not in _TEXTS:
        _TEXTS[robot] = EXAMPLES[robot].spec().urdf.read_text(encoding="utf-8")
    return _TEXTS[robot]


# ---------------------------------------------------------------------------
# Mutations: each takes (rng, text) and returns (what it did, the new file's bytes)

_START_TAG = re.compile(r"<([A-Za-z_][\w:.-]*)((?:\s+[\w:.-]+\s*=\s*\"[^\"]*\")*)\s*/?>")
_ATTRIBUTE = re.compile(r"([\w:.-]+)\s*=\s*\"([^\"]*)\"")
_NUMERIC_KEYS = {"xyz", "rpy", "value", "ixx", "ixy", "ixz", "iyy", "iyz", "izz", "lower", "upper", "effort",
                 "velocity", "damping", "friction"}
_ELEMENTS = ("inertial", "mass", "inertia", "origin", "axis", "limit", "parent", "child", "link", "joint", "visual",
             "collision", "geometry", "mesh", "dynamics", "safety_controller", "mimic", "material")


@dataclass(frozen=True)
class _Attribute:
    tag: str
    key: str
    value: str
    start: int  # of the value, in the text
    end: int


def _attributes(text: str, tags=None, keys=None) -> list[_Attribute]:
    found = []
    for tag in _START_TAG.finditer(text):
        if tags is not None and tag.group(1) not in tags:
            continue
        for attr in _ATTRIBUTE.finditer(tag.group(2)):
            if keys is not None and attr.group(1) not in keys:
                continue
            offset = tag.start(2)
            found.append(_Attribute(tag.group(1), attr.group(1), attr.group(2), offset + attr.start(2),
                                    offset + attr.end(2)))
    return found


def _elements(text: str, tag: str) -> list[tuple[int, int]]:
    pattern = re.compile(rf"<{tag}(?:\s[^<>]*?)?(?:/>|>.*?</{tag}\s*>)", re.S)
    return [(m.start(), m.end()) for m in pattern.finditer(text)]


def _splice(text: str, start: int, end: int, new: str) -> str:
    return text[:start] + new + text[end:]


def _set_value(text: str, attr: _Attribute, value: str) -> str:
    return _splice(text, attr.start, attr.end, value)


_BAD_NUMBERS = ("nan", "NaN", "inf", "-inf", "1e400", "-1e999", "1,5", "8_393", "١", "٣.٥", "１", "۲", "0x10", "1e",
                "e5", ".", "-", "+", "1.5.2", "--1", "1e+", "", " ", "1 2", "1\t0", "1 0 0 0", "0b1", "½", "1d3",
                "\u00a01", "1\u2009", "+-1", "1e5.5", "infinity", "one")
_GOOD_NUMBERS = ("0", "-0", "+0.5", ".5", "5.", "1E3", "1e-3", "-2.5e-1", "00012", "3.141592653589793")


def _numbers(rng: random.Random, text: str):
    attrs = _attributes(text, keys=_NUMERIC_KEYS)
    attr = rng.choice(attrs)
    words = attr.value.split(" ")
    if rng.random() < 0.6:
        new = rng.choice(_BAD_NUMBERS)
    else:
        new = rng.choice(_GOOD_NUMBERS)
    if len(words) > 1 and rng.random() < 0.7:
        k = rng.randrange(len(words))
        words[k] = new
        new = " ".join(words)
    return f"<{attr.tag} {attr.key}='{attr.value}'> -> '{new}'", _set_value(text, attr, new)


def _attributes_mutation(rng: random.Random, text: str):
    attrs = _attributes(text)
    attr = rng.choice(attrs)
    action = rng.choice(("remove", "rename", "empty", "duplicate", "unquoted"))
    key_start = text.rindex(attr.key, 0, attr.start)
    whole = (key_start, attr.end + 1)  # key="value"
    if action == "remove":
        new = _splice(text, whole[0], whole[1], "")
    elif action == "rename":
        new = _splice(text, key_start, key_start + len(attr.key), rng.choice((attr.key.upper(), attr.key + "_", "x" + attr.key)))
    elif action == "empty":
        new = _set_value(text, attr, "")
    elif action == "duplicate":
        new = _splice(text, whole[1], whole[1], f' {attr.key}="{attr.value}"')
    else:
        new = _splice(text, attr.start - 1, attr.end + 1, attr.value.split(" ")[0] or "x")
    return f"{action} {attr.key}= of <{attr.tag}> ('{attr.value}')", new


def _elements_removed(rng: random.Random, text: str):
    tag = rng.choice([t for t in _ELEMENTS if _elements(text, t)])
    spans = _elements(text, tag)
    start, end = rng.choice(spans)
    return f"remove <{tag}> at offset {start}", _splice(text, start, end, "")


def _elements_duplicated(rng: random.Random, text: str):
    tag = rng.choice([t for t in _ELEMENTS if _elements(text, t)])
    spans = _elements(text, tag)
    start, end = rng.choice(spans)
    return f"duplicate <{tag}> at offset {start}", _splice(text, end, end, "\n" + text[start:end])


_KINDS = ("revolute", "continuous", "prismatic", "fixed", "floating", "planar", "", "Revolute", "hinge", "ball")


def _joint_kinds(rng: random.Random, text: str):
    attrs = [a for a in _attributes(text, tags={"joint"}, keys={"type"})]
    attr = rng.choice(attrs)
    kind = rng.choice([k for k in _KINDS if k != attr.value])
    return f"joint type '{attr.value}' -> '{kind}' at offset {attr.start}", _set_value(text, attr, kind)


def _truncation(rng: random.Random, text: str):
    cut = rng.randrange(len(text))
    if rng.random() < 0.5:
        return f"cut at offset {cut}", text[:cut]
    line = text.rfind("\n", 0, cut) + 1
    return f"cut at line start {line}, closed with </robot>", text[:line] + "</robot>\n"


_ODD = ("\x00", "\x01", "\x08", "\x1b[31m", "\ufeff", "\u202e", "\u200b", "é", "😀", "&", "<", ">", "]]>", "\r",
        "\r\n", "&amp;", "&#0;", "&#x1F600;", "&#9;", "\"", "'", "\udcff", b"\xff", b"\xc3", b"\xed\xa0\x80")


def _odd_bytes(rng: random.Random, text: str):
    odd = rng.choice(_ODD)
    if rng.random() < 0.5:  # inside an attribute value
        attr = rng.choice(_attributes(text))
        at = rng.randint(attr.start, attr.end)
    else:
        at = rng.randrange(len(text))
    if isinstance(odd, bytes):
        data = text[:at].encode() + odd + text[at:].encode()
    else:
        data = (text[:at] + odd + text[at:]).encode("utf-8", "surrogatepass")
    return f"insert {odd!r} at offset {at}", data


def _names(rng: random.Random, text: str):
    attrs = _attributes(text, tags={"link", "joint", "parent", "child"}, keys={"name", "link"})
    attr = rng.choice(attrs)
    others = sorted({a.value for a in attrs if a.key == "name"})
    new = rng.choice(("", " ", attr.value + " ", attr.value.upper(), "a b", "ü̈nïcødé", "#body", "x/y", "universe",
                      "root_joint", "osc_codegen_tip", "&quot;q&quot;", "*/ int x; /*", "\u202eevil", "9lives",
                      rng.choice(others), rng.choice(others), "x" * 300))
    if new == attr.value:
        new = "renamed_" + new
    return f"<{attr.tag} {attr.key}='{attr.value}'> -> '{new}'", _set_value(text, attr, new)


_AXES = ("0 0 0", "1 1 0", "0 0 -1", "-1 0 0", "1e-13 0 0", "1e-6 0 0", "1e3 0 0", "1e300 0 0", "0.6 0.8 0",
         "1 0", "1 0 0 0", "nan 0 0", "0 0 1e-300", "1e-300 1e-300 1e-300", "1e150 1e150 0", "", "x y z")


def _axes(rng: random.Random, text: str):
    attrs = _attributes(text, tags={"axis"}, keys={"xyz"})
    if rng.random() < 0.25 or not attrs:  # a random unit axis
        v = np.array([rng.gauss(0, 1) for _ in range(3)])
        new = " ".join(repr(float(x)) for x in v / np.linalg.norm(v))
    else:
        new = rng.choice(_AXES)
    attr = rng.choice(attrs)
    return f"<axis xyz='{attr.value}'> -> '{new}' at offset {attr.start}", _set_value(text, attr, new)


_HUGE = ("1e308", "-1e308", "1e300", "1e16", "-1e16", "1e3", "1000.0001", "-1e3", "1e6", "1000001", "1e-308",
         "5e-324", "1e-30", "1e-300", "0", "-0.0", "1e10", "-5", "123456789")


def _huge(rng: random.Random, text: str):
    attrs = _attributes(text, tags={"origin", "mass", "inertia", "limit"},
                        keys={"xyz", "rpy", "value", "ixx", "ixy", "ixz", "iyy", "iyz", "izz", "lower", "upper"})
    attr = rng.choice(attrs)
    words = attr.value.split(" ")
    k = rng.randrange(len(words))
    words[k] = rng.choice(_HUGE)
    new = " ".join(words)
    return f"<{attr.tag} {attr.key}='{attr.value}'> -> '{new}' at offset {attr.start}", _set_value(text, attr, new)


MUTATIONS = {
    "numbers": _numbers,
    "attributes": _attributes_mutation,
    "elements removed": _elements_removed,
    "elements duplicated": _elements_duplicated,
    "joint kinds": _joint_kinds,
    "truncation": _truncation,
    "odd bytes": _odd_bytes,
    "names": _names,
    "axes": _axes,
    "huge values": _huge,
}


def _cases(seed: int, per_class: int):
    rng = random.Random(seed)
    for kind, mutate in MUTATIONS.items():
        for k in range(per_class):
            robot = ROBOTS[(k + len(kind)) % len(ROBOTS)]
            what, new = mutate(rng, _text(robot))
            yield kind, robot, what, new.encode("utf-8", "surrogatepass") if isinstance(new, str) else new


# ---------------------------------------------------------------------------
# Checks


@contextlib.contextmanager
def _deadline(seconds: int, label: str):
    def expired(signum, frame):
        raise TimeoutError(f"{label}: still running after {seconds} s (a hang)")

    previous = signal.signal(signal.SIGALRM, expired)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)


def _assert_short(message: str, label: str) -> None:
    """One line of ours (or a few short ones): no traceback, no parser noise."""
    lines = message.splitlines()
    assert 1 <= len(lines) <= 3, f"{label}: {len(lines)} lines: {message!r}"
    for line in lines:
        assert len(line) <= 600, f"{label}: a line of {len(line)} characters: {line!r}"
    for noise in ("Traceback", ".cpp", "Error:", "internal error"):
        assert noise not in message, f"{label}: '{noise}' in {message!r}"


def _load(path: Path, robot: str, label: str):
    """(robot, None) where it loads and passes the generator's dynamics checks; (None,
    message) where it is refused. Anything else fails the test."""
    with warnings.catch_warnings(record=True):
        warnings.simplefilter("always")
        try:
            loaded = load_robot(_spec(robot, path))
            check_dynamics(loaded.chain, GenerationOptions())
        except ModelError as err:
            return None, str(err)
        except Exception as err:  # noqa: BLE001 - what the test is for
            raise AssertionError(f"{label}: {type(err).__name__}: {err}") from err
    return loaded, None


def _run_main(path: Path, robot: str, out: Path, *extra: str) -> int:
    return main([str(path), *_robot_args(robot), "--out", str(out), "--quiet", *extra])


def _assert_refused_by_the_cli(capfd, path: Path, robot: str, label: str) -> None:
    out = path.parent / "out"
    code = _run_main(path, robot, out, "--functions", "pose")
    captured = capfd.readouterr()
    assert code == 1, f"{label}: exit {code}: {captured.err}"
    assert captured.out == "", f"{label}: printed {captured.out!r}"
    assert captured.err.startswith("osc-codegen: error: "), f"{label}: {captured.err!r}"
    _assert_short(captured.err.strip(), label)
    assert not out.exists(), f"{label}: refused but wrote {sorted(p.name for p in out.iterdir())}"


def _assert_functions_match(loaded, rng: np.random.Generator, label: str) -> None:
    options = GenerationOptions(functions=CHECKED_FUNCTIONS)
    built = {b.spec.key: b.function for b in build_functions(loaded.chain, options, "fuzz")}
    reference = Reference.of(loaded, options)
    nv = loaded.chain.nv
    for _ in range(POSES):
        q, qd = reference.random_configuration(rng), rng.uniform(-2.0, 2.0, nv)
        ref = reference.values(q, qd)
        pose = built["pose"](q=q, one=1.0)
        _close(pose["pos"], ref.position, label, "pose position")
        _close(pose["rot"], ref.rotation, label, "pose rotation")
        _close(built["jacobian"](q=q, one=1.0)["J"], ref.jacobian, label, "jacobian")
        _close(built["joint_gravity"](q=q, one=1.0)["g"], ref.joint_gravity, label, "joint_gravity")
        _close(built["omega"](q=q, one=1.0)["omega"], ref.omega, label, "omega")
        if np.linalg.cond(ref.omega) <= 1e6:
            dynamics = built["dynamics"](q=q, qd=qd, one=1.0)
            _close(dynamics["lambda"], ref.lambda_, label, "lambda")
            _close(dynamics["mu"], ref.mu, label, "mu")
            _close(dynamics["p"], ref.p, label, "p")


def _close(value, target, label: str, what: str) -> None:
    value = np.asarray(value.full() if hasattr(value, "full") else value, dtype=float)
    target = np.asarray(target, dtype=float)
    if value.shape != target.shape and value.size == target.size:  # the generated layout: column-major
        value = value.reshape(target.shape, order="F")
    assert value.shape == target.shape, f"{label}: {what} of shape {value.shape}, Pinocchio's {target.shape}"
    scale = max(np.linalg.norm(target), 1e-300)
    error = np.linalg.norm(value - target) / scale if np.linalg.norm(target) > 0 else np.linalg.norm(value)
    assert error <= TOLERANCE or np.linalg.norm(value - target) <= 1e-12, \
        f"{label}: {what} differs from Pinocchio's by {error:.3e} (relative)"


def _assert_generates(capfd, path: Path, robot: str, label: str, compile_it: bool) -> None:
    out = path.parent / "out"
    code = _run_main(path, robot, out)
    captured = capfd.readouterr()
    assert code == 0, f"{label}: exit {code}: {captured.err}"
    for line in captured.err.splitlines():
        assert line.startswith("osc-codegen: warning: "), f"{label}: {line!r}"
    files = sorted(p.name for p in out.iterdir())
    manifests = [name for name in files if name.endswith(".json")]
    assert len(manifests) == 1, f"{label}: {files}"
    name = manifests[0][:-len(".json")]
    assert {f"{name}.c", f"{name}.h", "CMakeLists.txt"} <= set(files), f"{label}: incomplete folder {files}"
    manifest = json.loads((out / manifests[0]).read_text())
    assert manifest["functions"], label
    if compile_it:
        subprocess.run(["gcc", *STRICT_FLAGS, "-O0", "-c", str(out / f"{name}.c"), "-o", str(path.parent / "f.o")],
                       check=True, capture_output=True)


def test_random_mutations_generate_or_are_refused_cleanly(capfd, tmp_path):
    with capfd.disabled():
        print(f"\nfuzz: seed {SEED} (OSC_FUZZ_SEED), {CASES_PER_CLASS} cases per class (OSC_FUZZ_CASES)")
    outcomes: dict[str, dict[str, int]] = {kind: {"loaded": 0, "refused": 0, "unchanged": 0} for kind in MUTATIONS}
    candidates, failures = [], []
    for number, (kind, robot, what, data) in enumerate(_cases(SEED, CASES_PER_CLASS)):
        label = f"seed {SEED} case {number} [{kind}] {robot}: {what}"
        if data == _text(robot).encode("utf-8"):
            outcomes[kind]["unchanged"] += 1
            continue
        folder = tmp_path / f"case{number}"
        folder.mkdir()
        path = folder / f"{robot}.urdf"
        path.write_bytes(data)
        capfd.readouterr()
        try:
            with _deadline(CASE_SECONDS, label):
                loaded, refusal = _load(path, robot, label)
                leaked = capfd.readouterr()
                assert leaked.out == "" and leaked.err == "", f"{label}: printed {leaked.out + leaked.err!r}"
                if refusal is not None:
                    _assert_short(refusal, label)
                    _assert_refused_by_the_cli(capfd, path, robot, label)
                    outcomes[kind]["refused"] += 1
                else:
                    outcomes[kind]["loaded"] += 1
                    candidates.append((label, path, robot, loaded))
        except (AssertionError, TimeoutError) as err:
            failures.append(str(err).splitlines()[0])
    rng = random.Random(SEED)
    sample = rng.sample(candidates, min(SAMPLED, len(candidates)))
    poses = np.random.default_rng(SEED)
    for k, (label, path, robot, loaded) in enumerate(sample):
        try:
            with _deadline(CASE_SECONDS, label):
                try:
                    _assert_functions_match(loaded, poses, label)
                except ModelError as err:  # a refusal the generator makes after the checks: still ours
                    _assert_short(str(err), label)
                    _assert_refused_by_the_cli(capfd, path, robot, label)
                    continue
                if k < GENERATED:
                    _assert_generates(capfd, path, robot, label, compile_it=k < COMPILED)
        except (AssertionError, TimeoutError) as err:
            failures.append(str(err).splitlines()[0])
        except subprocess.CalledProcessError as err:
            failures.append(f"{label}: gcc failed: {err.stderr.decode(errors='replace')[:300]}")
    with capfd.disabled():
        print(f"fuzz: seed {SEED}: " + "; ".join(
            f"{kind} {o['loaded']} loaded, {o['refused']} refused" + (f", {o['unchanged']} no-op" if o["unchanged"] else "")
            for kind, o in outcomes.items()) + f"; {len(sample)} checked against Pinocchio")
    assert not failures, f"{len(failures)} failing cases (seed {SEED}):\n" + "\n".join(failures[:30])
    assert sum(o["refused"] for o in outcomes.values()) > 0 and candidates


# ---------------------------------------------------------------------------
# The corpus: mutants that once failed, with what they give now


def _corpus() -> list[dict]:
    return json.loads(CORPUS.read_text(encoding="utf-8"))


def _apply(entry: dict) -> str:
    """The robot's file with each edit made: the first ``find`` after ``after`` (or from
    the start) replaced by ``replace``."""
    text = _text(entry["robot"])
    for edit in entry["edits"]:
        start = text.index(edit["after"]) if edit.get("after") else 0
        at = text.index(edit["find"], start)
        text = text[:at] + edit["replace"] + text[at + len(edit["find"]):]
    return text


@pytest.mark.parametrize("entry", _corpus(), ids=lambda e: e["id"])
def test_corpus_case(capfd, tmp_path, entry):
    path = tmp_path / f"{entry['robot']}.urdf"
    path.write_text(_apply(entry), encoding="utf-8")
    out = tmp_path / "out"
    capfd.readouterr()
    code = _run_main(path, entry["robot"], out, "--functions", "pose", *entry.get("args", ()))
    captured = capfd.readouterr()
    assert captured.out == ""
    if entry["now"] == "refused":
        assert code == 1, captured.err
        assert captured.err.startswith("osc-codegen: error: "), captured.err
        _assert_short(captured.err.strip(), entry["id"])
        assert not out.exists()
    else:
        assert code == 0, captured.err
        assert all(line.startswith("osc-codegen: warning: ") for line in captured.err.splitlines()), captured.err
        assert (out / "CMakeLists.txt").is_file()
    for word in entry["words"]:
        assert word in captured.err, (word, captured.err)
