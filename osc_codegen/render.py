"""Stage 4: render C. CasADi's code generator plus thin jinja2 templates.

Returns a mapping of file names to text and writes nothing. Every decision
(names, sizes, which outputs a function fills, the manifest) is made here in
Python; the templates only lay the text out.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import casadi as ca
import jinja2

from . import __version__
from .catalog import (
    BASE_DOFS,
    FACTOR_OUTPUTS,
    PAYLOAD_LAYOUT,
    RETURNS,
    GenerationOptions,
    argument_shape,
    batch_signature,
    c_signature,
    casadi_name,
    lane_kernel_name,
    size_words,
)
from .compact_c import package_source
from .errors import UsageError
from .functions import BuiltFunction, build_functions
from .lanes import declarations, lane_kernel, transpose_stages, vectors
from .mjcf import state_layout
from .model import RESIDUE, ROUND_OFF, LoadedRobot, residue_bound
from .split import stage_starts
from .verify import Accuracy, check_at_generation


@dataclass(frozen=True)
class Package:
    """A generated folder: file name → text, and the manifest as data."""

    name: str
    files: dict[str, str]
    manifest: dict


def environment() -> jinja2.Environment:
    """One jinja environment: strict about undefined names, no stray whitespace."""
    return jinja2.Environment(
        loader=jinja2.FunctionLoader(_load_template),
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
        keep_trailing_newline=True,
        autoescape=False,
    )


def _load_template(name: str) -> str:
    """From the repository's ``templates/`` (a source checkout or an editable install),
    else from the installed package ``osc_codegen.templates`` (a wheel maps it there)."""
    source_tree = Path(__file__).resolve().parent.parent / "templates" / name
    if source_tree.is_file():
        return source_tree.read_text(encoding="utf-8")
    return resources.files("osc_codegen.templates").joinpath(name).read_text(encoding="utf-8")


def render_package(
    robot: LoadedRobot, built: tuple[BuiltFunction, ...], options: GenerationOptions, name: str,
    report: bool = False, accuracy: Accuracy | None = None,
) -> Package:
    """The C header, the C source, the manifest and a CMakeLists.txt for one robot
    (and, with ``report``, a Markdown summary ``REPORT.md``); ``accuracy``: what generation
    measured (verify.check_at_generation), recorded in the manifest (None: not checked)."""
    if options.contacts != len(robot.spec.contacts):
        raise UsageError(f"the options stack {options.contacts} contact frames and the robot {len(robot.spec.contacts)} "
                         "(GenerationOptions.contacts is len(RobotSpec.contacts))")
    chain = robot.chain
    manifest = build_manifest(robot, built, options, name, accuracy)
    factoring = any(b.spec.factored for b in built)
    compact_code, works = package_source([(b.function.name(), b.compact) for b in built if b.compact is not None],
                                         options.real)
    context = {
        "name": name,
        "NAME": name.upper(),
        "robot": c_comment(chain.name),
        "tip": c_comment(robot.spec.tip),
        "frame": options.frame,
        "algorithm": options.algorithm,
        "nq": chain.nq,
        "nv": chain.nv,
        "task_dim": options.task_dim,
        "task": " ".join(options.tasks[options.contacts]),
        "blocks": [(f"{b['rows'][0]}-{b['rows'][1] - 1}", c_comment(b["tip"]), " ".join(b["task"]),
                    "contact" if b.get("contact") else "tip")
                   for b in (_tip_blocks(robot, options) if chain.tips else [])],
        "pivot_threshold": c_literal(options.pivot_threshold, options.real),
        "joints": [(_coordinate_label(chain, k), c_comment(link.joint), _kind_label(chain, k))
                   for k, link in enumerate(chain.links) if link.coordinates],
        "ball": any(link.kind == "ball" for link in chain.links),
        "base": c_comment(chain.base.joint) if chain.base is not None else None,
        "gravity": " ".join(repr(g) for g in chain.gravity),
        "functions": [_function_context(b, chain, name, options, works) for b in built],
        "casadi_code": casadi_source(built, name, options.real, compact_code),
        "real": options.real,
        "real_max": "FLT_MAX" if options.real == "float" else "DBL_MAX",
        "zero": c_literal(0.0, options.real),
        "batch": options.batch,
        # The helpers each build calls, so that a subset such as ``--functions omega`` has no unused one.
        "pivot_checks": _pivot_checks(built, name.upper(), options.real),
        "balances_stance": any(b.spec.balances_stance for b in built),
        "contacts": [(options.contacts, options.contact_dim, chain.nv - BASE_DOFS)] if options.contacts else [],
        "fills_nan": options.batch or factoring,
        # The lane width by instruction set, in doubles (twice as many floats).
        "lanes": [(macro, width * (2 if options.real == "float" else 1)) for macro, width in BATCH_LANES],
        "libm": {op: f"{op}f" if options.real == "float" else op for op in ("sin", "cos", "fabs")},
        "vector_math": _vector_math(options.real),
        "transposes": _transposes(options.real),
        "casadi_version": ca.__version__,
        "version": __version__,
    }
    env = environment()
    files = {
        f"{name}.h": env.get_template("robot.h.jinja").render(context),
        f"{name}.c": env.get_template("robot.c.jinja").render(context),
        "CMakeLists.txt": env.get_template("CMakeLists.txt.jinja").render(context),
        f"{name}.json": json.dumps(manifest, indent=2, sort_keys=True, ensure_ascii=True) + "\n",
    }
    if report:
        files["REPORT.md"] = env.get_template("REPORT.md.jinja").render(_report_context(robot, built, manifest))
    return Package(name, files, manifest)


#: The batch twins' lane width in doubles where each instruction-set macro is defined, widest
#: first, and without any (SSE2, NEON: 16-byte vectors).
BATCH_LANES = (("__AVX512F__", 8), ("__AVX__", 4), (None, 2))

#: glibc's vector sin and cos (libmvec, glibc 2.22 on, x86-64): for each lane width in doubles,
#: the instruction-set macro each variant needs and the prefix of its name in the vector ABI
#: (``_ZGVdN4v_sin``: AVX2, 4 lanes), preferred first. A float build has twice the lanes and
#: names ending in ``f``.
VECTOR_MATH = ((8, "__AVX512F__", "e"), (4, "__AVX2__", "d"), (4, "__AVX__", "c"), (2, "__SSE2__", "b"))


def _vector_math(real: str) -> list[dict]:
    """The libmvec variants the template may select, for this real type."""
    wide = 2 if real == "float" else 1
    suffix = "f" if real == "float" else ""
    return [{"lanes": lanes * wide, "macro": macro,
             "sin": f"_ZGV{isa}N{lanes * wide}v_sin{suffix}", "cos": f"_ZGV{isa}N{lanes * wide}v_cos{suffix}"}
            for lanes, macro, isa in VECTOR_MATH]


def _transposes(real: str) -> list[dict]:
    """The in-register transposition for every lane width a build may select (the widest
    vector, or a narrower power-of-two override), as shuffle index lists."""
    widest = max(width for _, width in BATCH_LANES) * (2 if real == "float" else 1)
    return [{"lanes": lanes, "steps": [(i, j, ", ".join(map(str, first)), ", ".join(map(str, second)))
                                        for i, j, first, second in transpose_stages(lanes)],
             "lane0": ", ".join(map(str, (lanes, *range(1, lanes)))),
             "up": ", ".join(map(str, (0, *range(lanes - 1))))}
            for lanes in (2 ** k for k in range(1, widest.bit_length()))]


def _batch_context(b: BuiltFunction, chain, name: str, options: GenerationOptions) -> dict:
    """What the template lays out for one twin: the lane kernel (lanes.py), cut where the
    scalar function is cut into stages, the blocks each argument holds per robot, the
    per-robot check the scalar wrapper applies, and the scalar calls of the portable path."""
    kernel = lane_kernel(b.whole, stage_starts(b.whole, options.stage_operations))
    spec, real = b.spec, options.real
    sizes = {a.name: math.prod(_shape(a, chain, options)) or 1 for a in spec.inputs + spec.outputs}
    kernel_sizes = dict(kernel.inputs + kernel.results)
    for a in spec.inputs + spec.outputs:
        if kernel_sizes.get(a.name) != sizes[a.name]:  # the catalogue and CasADi agree on every block
            raise AssertionError(f"{spec.key}: {a.name} has {kernel_sizes.get(a.name)} entries in CasADi, "
                                 f"{sizes[a.name]} in the catalogue")
    kernel_name = lane_kernel_name(name, spec.key)
    parameters = [f"const {real} *{n}" for n, _ in kernel.inputs] + [f"{real} *{n}" for n, _ in kernel.results]
    read = [n for n, _ in kernel.read]
    passed = read + [n for n, _ in kernel.results]  # what the stages get, as one vector per entry
    arrays = declarations(tuple(f"{vectors(n)}[{size}]" for n, size in kernel.read + kernel.results), per_line=6)
    return {
        "signature": batch_signature(spec, name, real),
        "kernel": kernel_name,
        "stages": [{"name": f"{kernel_name}{k}", "statements": statements,
                    "unused": [vectors(n) for n in passed if n in unused]}
                   for k, (statements, unused) in enumerate(zip(kernel.stages, kernel.unused))],
        # The inputs some statement reads, transposed into one vector per entry first; the
        # results transposed back last; an input nothing reads is only named.
        "loads": [(vectors(n), n, size) for n, size in kernel.read],
        "stores": [(n, vectors(n), size) for n, size in kernel.results],
        # What the kernel declares, in order: a kernel cut into stages its shared work slots w
        # and the vectors; a whole one the vectors and its locals.
        "declarations": [f"w[{kernel.slots}]", *arrays] if kernel.staged else [*arrays, *declarations(kernel.locals)],
        "ignored": [n for n, _ in kernel.inputs if n not in read],
        "staged": kernel.staged,
        "operations": kernel.operations,
        "inputs": [(a.name, sizes[a.name]) for a in spec.inputs],
        "outputs": [(a.name, sizes[a.name]) for a in spec.outputs],
        "factors": [(n, options.task_dim if n in FACTOR_OUTPUTS else BASE_DOFS) for n in spec.check_outputs],
        # A full group's blocks where they lie; a last, partial group's copies, so that nothing
        # past count is read or written. The factor's outputs are locals either way.
        "full_arguments": [f"osc_{n}" if n in spec.check_outputs else f"{n} + osc_first * {size}"
                           for n, size in kernel.inputs + kernel.results],
        "part_arguments": [f"osc_{n}" if n in spec.check_outputs else f"part_{n}"
                           for n, _ in kernel.inputs + kernel.results],
        "kernel_parameters": parameters,
        "stage_parameters": ["w", *map(vectors, passed)],
        "stage_declaration": [f"{name}_lanes *w", *[f"const {name}_lanes *{vectors(n)}" for n in read],
                              *[f"{name}_lanes *{vectors(n)}" for n, _ in kernel.results]],
        # The portable path: robot k's scalar call on its blocks (a scalar argument by value).
        "scalar_call": f"{name}_{spec.key}(" + ", ".join(
            [f"{a.name}[osc_robot]" if a.scalar else f"{a.name} + osc_robot * {sizes[a.name]}" for a in spec.inputs]
            + [f"{a.name} + osc_robot * {sizes[a.name]}" for a in spec.outputs]) + ")",
        # The scalar wrapper's refusal before any work, on this robot's damping.
        "refusals": _refusals(spec, "damping[osc_robot]", f"(stance + osc_robot * {options.contacts})", options),
    }


def _coordinate_label(chain, k: int) -> str:
    """Where the joint of link ``k`` sits in q (and, where q̇'s index differs, in q̇)."""
    i, v = chain.q_index(k), chain.v_offset + k
    if chain.links[k].kind == "ball":
        return f"{i}-{i + 3} (qd {v}-{v + 2})"
    return str(i) if i == v else f"{i} (qd {v})"


def _kind_label(chain, k: int) -> str:
    return chain.links[k].kind + ("" if k in chain.carrying else ", free branch")


def generate_package(robot: LoadedRobot, options: GenerationOptions, name: str, report: bool = False,
                     allow_inaccurate: bool = False) -> Package:
    """Stages 3 and 4 in one call: trace and build the functions, check them against the
    reference (refused where inaccurate, unless ``allow_inaccurate``), render the folder."""
    built = build_functions(robot.chain, options, name)
    accuracy = check_at_generation(robot, built, options, allow_inaccurate)
    return render_package(robot, built, options, name, report, accuracy)


def _internals(b: BuiltFunction) -> str:
    """How a function was traced, for the report: its internal frames and, where it needs Ω,
    how many bodies eq. 58 carried as columns."""
    frames = "DH-like frames" if b.framing == "dh" else "URDF frames"
    return frames if b.compliance_columns is None else f"{frames}, {b.compliance_columns} columns"


def _report_context(robot: LoadedRobot, built: tuple[BuiltFunction, ...], manifest: dict) -> dict:
    """The report's facts, all from the manifest and the chain (escaped for Markdown)."""
    chain = robot.chain

    def md(text: str) -> str:
        return c_comment(text).replace("|", "?").replace("`", "?")

    return {
        "name": manifest["name"],
        "robot": md(chain.name),
        "version": manifest["versions"]["osc-codegen"],
        "casadi_version": manifest["versions"]["casadi"],
        "pinocchio_version": manifest["versions"]["pinocchio"],
        "urdf_file": md(manifest["urdf"]["file"]),
        "urdf_sha256": manifest["urdf"]["sha256"],
        "tip": md(robot.spec.tip),
        "tip_offset": " ".join(repr(v) for v in manifest["tip_offset"]),
        "gravity": " ".join(repr(g) for g in manifest["gravity"]),
        "joints": [{"name": md(link.joint), "kind": link.kind, "armature": repr(link.armature)}
                   for link in chain.links if link.coordinates],
        "locked": [(md(j), repr(v)) for j, v in chain.locked],
        "nq": manifest["nq"],
        "nv": manifest["nv"],
        "task": ",".join(manifest["task"]),
        "task_dim": manifest["task_dim"],
        "frame": manifest["frame"],
        "real": manifest["real"],
        "pivot_threshold": repr(manifest["pivot_threshold"]),
        "payload": " ".join(manifest["payload"]) if manifest["payload"] else "",
        "constants": _constants_line(float(manifest["snap_tolerance"])),
        "functions": [{"symbol": manifest["functions"][b.spec.key]["symbol"], "ops": b.ops,
                       "equations": b.spec.equations, "summary": b.spec.summary.replace("|", "/"),
                       "internals": _internals(b)} for b in built],
    }


def _constants_line(tolerance: float) -> str:
    """How the robot's constants were read (model.RESIDUE, model.snap_rotation)."""
    if tolerance == 0.0:
        return "constant rotations, offsets and inertias as Pinocchio computes them (`--snap-angles 0`)."
    residues = (f"entries within {RESIDUE}·ε ({residue_bound():.2g}) of their object's largest taken as exact "
                "zeros (and rotation entries that near ±1 as ±1)")
    if tolerance == ROUND_OFF:
        return f"{residues}; the default."
    return f"{residues}; constant rotations snapped to exact values within {tolerance!r} (`--snap-angles`)."


def casadi_source(built: tuple[BuiltFunction, ...], name: str, real: str = "double", compact: str = "") -> str:
    """CasADi's C for every straight-line function, as CasADi writes it (never edited as
    text), then ``compact``: the compact functions' C (compact_c.py)."""
    generator = ca.CodeGenerator(
        casadi_name(name, "casadi") + ".c",
        {"prefix": f"{name}_", "with_header": False, "with_export": True, "casadi_real": real,
         "casadi_int": "int", "static_aux": True},
    )
    for b in built:
        if b.compact is None:
            generator.add(b.function)
    return generator.dump() + compact


def _function_context(b: BuiltFunction, chain, name: str, options: GenerationOptions, works: dict[str, int]) -> dict:
    spec, f, real = b.spec, b.function, options.real
    NAME = name.upper()
    results = [a.name for a in spec.outputs] + list(spec.check_outputs)
    checks = _checks(spec, NAME, real)
    return {
        "key": spec.key,
        "casadi_name": f.name(),
        "summary": spec.summary,
        "equations": spec.equations,
        "check": spec.check,
        "signature": c_signature(spec, name, real),
        "docs": [(a.name, size_words(a.size, name, max(1, len(chain.tips))), a.doc) for a in spec.inputs + spec.outputs],
        "arg_pointers": [f"&{a.name}" if a.size == "scalar" else a.name for a in spec.inputs]
        + ["&one"],
        "one": c_literal(1.0, real),
        "res_pointers": results,
        "outputs": [(a.name, math.prod(_shape(a, chain, options))) for a in spec.outputs],
        # The C condition under which the inputs are refused before any work.
        "refusals": _refusals(spec, "damping", "stance", options),
        # The relative pivot threshold the wrapper applies after the call.
        "checks": checks,
        # The arrays the checks read, declared in pairs (pivots and diagonal) as the call fills them.
        "check_arrays": list(dict.fromkeys(tuple(c["arrays"]) for c in checks)),
        "n_arg": max(1, int(f.sz_arg())) if b.compact is None else b.compact.n_in,
        "n_res": max(1, int(f.sz_res())) if b.compact is None else b.compact.n_out,
        # CasADi's generated code for an SX function keeps its work in local variables
        # (its sz_w() is its interpreter's size, unused in C); a function cut into stages
        # (split.py) is an MX function whose work vector carries the values between them.
        # The sanitizer test would catch a write past these arrays.
        "n_iw": max(1, int(f.sz_iw())) if f.is_a("MXFunction") else 1,
        "n_w": (max(1, int(f.sz_w())) if f.is_a("MXFunction") else 1) if b.compact is None else works[f.name()],
        "batch": _batch_context(b, chain, name, options) if options.batch else None,
    }


def _mujoco_layout(robot: LoadedRobot) -> dict:
    """MuJoCo's state beside the package's q and q̇ (mjcf.state_layout): the base first."""
    chain = robot.chain
    base = ((chain.base.joint, 0, 0),) if chain.base is not None else ()
    joints = tuple((link.joint, chain.q_index(i), chain.v_offset + i) for i, link in enumerate(chain.links)
                   if link.coordinates)
    return state_layout(robot.mujoco.mujoco_model, base + joints)


def build_manifest(robot: LoadedRobot, built: tuple[BuiltFunction, ...], options: GenerationOptions, name: str,
                   accuracy: Accuracy | None = None) -> dict:
    """What the folder holds, derived from the function list; deterministic."""
    import pinocchio as pin

    chain = robot.chain
    return {
        "name": name,
        "robot": chain.name,
        "nq": chain.nq,
        "nv": chain.nv,
        "task_dim": options.task_dim,
        "task": list(options.tasks[options.contacts]),  # the first --tip frame's, as "tip" and "tip_offset"
        "joints": list(chain.joints),
        "floating_base": chain.base.joint if chain.base is not None else None,
        "free_branches": [link.joint for k, link in enumerate(chain.links) if k not in chain.carrying],
        "tip": robot.spec.tip,
        "frame": options.frame,
        "gravity": list(chain.gravity),
        "gravity_source": robot.gravity_source,
        "locked": [{"joint": j, "value": v} for j, v in chain.locked],
        "pivot_threshold": options.pivot_threshold,
        "real": options.real,
        "snap_tolerance": robot.spec.snap_tolerance,
        "residue_bound": residue_bound(robot.spec.snap_tolerance > 0.0),
        "tip_offset": list(robot.spec.tip_offset),
        "armature": [{"joint": j, "value": v} for j, v in robot.spec.armature],
        "joint_kinds": list(chain.joint_kinds),
        "algorithm": options.algorithm,
        "frames": options.framing,
        "stage_operations": options.stage_operations,
        "staged": [b.spec.key for b in built if b.function.is_a("MXFunction")],
        "payload": list(PAYLOAD_LAYOUT) if options.payload else None,
        **({"tips": _tip_blocks(robot, options)} if chain.tips else {}),
        **({"mujoco": _mujoco_layout(robot)} if robot.mujoco is not None else {}),
        **({"batch": True} if options.batch else {}),
        "functions": {
            b.spec.key: {
                "symbol": f"{name}_{b.spec.key}",
                **({"batch_symbol": f"{name}_{b.spec.key}_batch"} if options.batch else {}),
                "arguments": [
                    {"name": a.name, "direction": "in", "shape": _shape(a, chain, options)}
                    for a in b.spec.inputs
                ]
                + [
                    {"name": a.name, "direction": "out", "shape": _shape(a, chain, options)}
                    for a in b.spec.outputs
                ],
                "returns": RETURNS[b.spec.check],
                "ops": b.ops,
                "equations": b.spec.equations,
                "frames": b.framing,
                "compliance_columns": b.compliance_columns,
                **({"form": "compact"} if b.compact is not None else {}),
                **({"error_at_generation": accuracy.errors[b.spec.key]} if accuracy is not None else {}),
            }
            for b in built
        },
        "generation_check": accuracy.summary() if accuracy is not None else None,
        "urdf": {"file": robot.urdf_name, "sha256": robot.urdf_sha256},
        "versions": {"osc-codegen": __version__, "casadi": ca.__version__, "pinocchio": pin.__version__},
    }


def _refusals(spec, damping: str, stance: str, options: GenerationOptions) -> list[tuple[str, int]]:
    """The C conditions under which a function refuses its inputs before any work, each with
    its return code, in order: a damping that is not finite and > 0 (1), a stance weight that
    is not finite and >= 0 (2; NaN fails every comparison)."""
    refusals = []
    if spec.refuses_damping:
        refusals.append((_damping_refused(damping, options.real), 1))
    if spec.balances_stance:
        largest = "FLT_MAX" if options.real == "float" else "DBL_MAX"
        zero = c_literal(0.0, options.real)
        refusals.append((" || ".join(f"!({stance}[{k}] >= {zero}) || !({stance}[{k}] <= {largest})"
                                     for k in range(options.contacts)), 2))
    return refusals


#: The pivot checks of the C wrappers, in the order they are emitted: what each helper checks.
PIVOT_CHECKS = {
    "factor_ok": "1 where every pivot of the Cholesky factor of Omega is finite and above\n"
                 "   `threshold` times Omega's largest diagonal entry, 0 otherwise (NaN fails).",
    "contacts_ok": "The same for the contact rows alone, the first CONTACT_DIM (wbc_damped: they are\n"
                   "   not damped).",
    "stance_ok": "The same for the 6 x 6 Gram matrix of the stance contacts' base columns (wbc's code 2).",
}


def _checks(spec, NAME: str, real: str) -> list[dict]:
    """The pivot checks a function's wrapper makes after the call, in order: the helper, the
    arrays it reads (name, size), how many pivots it checks, the relative threshold and the
    code where it fails. A damped factor's pivots need only be finite and positive (threshold 0)."""
    threshold, zero = f"{NAME}_PIVOT_THRESHOLD", c_literal(0.0, real)
    rows, contact_rows, base = f"{NAME}_TASK_DIM", f"{NAME}_CONTACT_DIM", str(BASE_DOFS)
    factor = [("pivots", rows), ("omega_diag", rows)]
    stance = [("stance_pivots", base), ("stance_diag", base)]
    checks = {"none": [], "factor": [("factor_ok", factor, rows, threshold, 1)],
              "damped": [("factor_ok", factor, rows, zero, 1)],
              "stance": [("factor_ok", factor, rows, threshold, 1), ("stance_ok", stance, base, threshold, 2)],
              "damped_stance": [("factor_ok", factor, rows, zero, 1), ("contacts_ok", factor, contact_rows, threshold, 1),
                                ("stance_ok", stance, base, threshold, 2)]}[spec.check]
    return [{"helper": helper, "arrays": arrays, "count": count, "threshold": value, "code": code}
            for helper, arrays, count, value, code in checks]


def _pivot_checks(built, NAME: str, real: str) -> list[tuple[str, str, str]]:
    """The pivot-check helpers some wrapper calls, in PIVOT_CHECKS' order: (name, count, comment)."""
    counts = {check["helper"]: check["count"] for b in built for check in _checks(b.spec, NAME, real)}
    return [(helper, counts[helper], comment) for helper, comment in PIVOT_CHECKS.items() if helper in counts]


def _damping_refused(damping: str, real: str) -> str:
    """The C condition under which a damped function refuses its damping before any work:
    not finite and > 0 (NaN fails both comparisons)."""
    return f"!({damping} > {c_literal(0.0, real)}) || !({damping} <= {'FLT_MAX' if real == 'float' else 'DBL_MAX'})"


def _tip_blocks(robot: LoadedRobot, options: GenerationOptions) -> list[dict]:
    """Several task frames: each one's tip, axes, offset, rows of the stacked task vector, and
    ``"contact": true`` on a contact frame (the first ``options.contacts``)."""
    blocks, start = [], 0
    for k, ((tip, offset), task) in enumerate(zip(robot.spec.tips, options.tasks)):
        blocks.append({"tip": tip, "task": list(task), "tip_offset": list(offset), "rows": [start, start + len(task)],
                       **({"contact": True} if k < options.contacts else {})})
        start += len(task)
    return blocks


def _shape(argument, chain, options: GenerationOptions) -> list[int]:
    return argument_shape(argument.size, chain.nq, chain.nv, options.task_dim, max(1, len(chain.tips)),
                          options.contacts, options.contact_dim)


def c_literal(value: float, real: str) -> str:
    """A C literal of the generated code's real type (``1e-12`` or ``1e-06f``)."""
    text = repr(float(value))
    return text + "f" if real == "float" else text


def c_comment(text: str) -> str:
    """A string from the robot file made safe inside a C comment or string: printable
    ASCII only, no comment terminators, no backslashes or quotes."""
    safe = "".join(ch if 32 <= ord(ch) < 127 else "?" for ch in text)
    return safe.replace("*/", "*?").replace("/*", "?*").replace("\\", "?").replace('"', "?")


__all__ = ["FACTOR_OUTPUTS", "Package", "generate_package", "render_package"]
