"""The package's shape: one authority per idea, no import cycle, a runtime without the generator."""

from __future__ import annotations

import ast
import inspect
import re
import subprocess
import sys
from pathlib import Path

import pytest

import osc_codegen
from osc_codegen import catalog, errors
from osc_codegen.binding import Robot
from osc_codegen.catalog import FUNCTIONS, GenerationOptions
from osc_codegen.errors import OscCodegenError, UsageError

from helpers import REPO

PACKAGE = REPO / "osc_codegen"


def _imports(path: Path) -> set[str]:
    """The package modules ``path`` imports, at any depth of the file (inside functions too)."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom) and node.level == 1:
            if node.module:
                found.add(node.module.split(".")[0])
            else:
                found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and (node.module or "").startswith("osc_codegen."):
            found.add(node.module.split(".")[1])
    return found


def test_the_import_graph_has_no_cycle():
    graph = {p.stem: _imports(p) - {p.stem} for p in PACKAGE.glob("*.py") if p.stem != "__init__"}
    state: dict[str, str] = {}

    def visit(module: str, path: list[str]) -> None:
        if state.get(module) == "done":
            return
        if state.get(module) == "open":
            pytest.fail("import cycle: " + " -> ".join(path[path.index(module):] + [module]))
        state[module] = "open"
        for imported in sorted(graph.get(module, ())):
            visit(imported, path + [module])
        state[module] = "done"

    for module in sorted(graph):
        visit(module, [])


def _modules_after(code: str) -> set[str]:
    done = subprocess.run([sys.executable, "-c", code + "\nimport sys\nprint(' '.join(sorted(sys.modules)))"],
                          capture_output=True, text=True, check=True, cwd=REPO)
    return set(done.stdout.split())


def test_load_imports_neither_casadi_nor_pinocchio(generator):
    # A fresh interpreter: pytest has imported both already.
    folder = generator.example("ur5").folder
    loaded = _modules_after(f"import osc_codegen\nr = osc_codegen.load({str(folder)!r})\nr.lambda_([0.3] * 6)")
    assert "osc_codegen.binding" in loaded and "osc_codegen.runtime" in loaded
    assert not {m for m in loaded if m.split(".")[0] in ("casadi", "pinocchio")}


def test_the_catalogue_and_the_errors_import_neither_casadi_nor_pinocchio():
    loaded = _modules_after("import osc_codegen.catalog, osc_codegen.errors")
    assert not {m for m in loaded if m.split(".")[0] in ("casadi", "pinocchio", "jinja2")}


def test_every_refusal_derives_from_one_base_exported_by_the_package():
    classes = [c for c in vars(errors).values() if isinstance(c, type) and issubclass(c, Exception)]
    assert len(classes) >= 7
    assert all(issubclass(c, OscCodegenError) for c in classes)
    assert all(getattr(osc_codegen, c.__name__) is c for c in classes)


def test_binding_methods_are_derived_from_the_catalogue_with_todays_names_and_defaults():
    for spec in FUNCTIONS:
        method = getattr(Robot, spec.method)
        names = [p for p in inspect.signature(method).parameters if p != "self"]
        assert names == [a.name for a in spec.inputs], spec.key
    osc = inspect.signature(Robot.osc_damped).parameters
    assert osc["tau0"].default is None and osc["damping"].default == 1e-4
    assert hasattr(Robot, "lambda_") and not hasattr(Robot, "lambda")


def test_options_refuse_what_cannot_be_generated():
    for bad in ({"frame": "tool"}, {"real": "half"}, {"algorithm": "crba"}, {"framing": "dhx"},
                {"task": ("rx", "x")}, {"task": ()}, {"functions": ("inverse_dynamics",)},
                {"pivot_threshold": 1.0}, {"stage_operations": 10}):
        with pytest.raises(UsageError):
            GenerationOptions(**bad)


def test_options_take_the_pivot_threshold_of_their_real_type():
    assert GenerationOptions().pivot_threshold == 1e-12
    assert GenerationOptions(real="float").pivot_threshold == 1e-6
    assert GenerationOptions(real="float", pivot_threshold=1e-5).pivot_threshold == 1e-5


def test_the_readme_function_table_lists_the_catalogue():
    rows = re.findall(r"^\| `NAME_(\w+)\(([^)]*)\)` \|", (REPO / "README.md").read_text(encoding="utf-8"), re.M)
    assert [(key, [a.strip() for a in args.split(",")]) for key, args in rows] == \
        [(s.key, [a.name for a in s.inputs + s.outputs]) for s in FUNCTIONS]


def test_the_api_reference_is_made_from_the_catalogue():
    on_disk = (REPO / "docs" / "api.md").read_text(encoding="utf-8")
    assert on_disk == catalog.api_reference(), "docs/api.md is stale; run python tests/update_golden.py"


#: The team's design notes beside the repository: the code must not point a user there.
OUTSIDE = "shared/" + "design"


def test_the_code_cites_only_files_inside_the_repository():
    for path in [*PACKAGE.glob("*.py"), *(REPO / "tests").glob("*.py"), *(REPO / "templates").iterdir()]:
        if path == Path(__file__):
            continue
        text = path.read_text(encoding="utf-8")
        assert OUTSIDE not in text and "design note" not in text, path
        for cited in re.findall(r"docs/[\w.-]+\.md", text):
            assert (REPO / cited).is_file(), f"{path.name} cites {cited}, which does not exist"


#: The modules that compute the model's constants (docs/conventions.md, "Reproducible output").
_CONSTANT_MODULES = ("model.py", "frames.py", "mjcf.py", "recursions.py", "kinematics.py", "linalg.py", "spatial.py")
#: What dispatches on the processor: numpy's BLAS calls and vectorised maths, and the C library's
#: transcendental functions (math.sqrt, math.hypot and arithmetic are correctly rounded everywhere).
_DISPATCHED = {"np": {"dot", "matmul", "linalg", "cross", "inner", "outer", "einsum", "tensordot", "sum", "sin",
                      "cos", "tan", "arctan2", "exp", "log", "vdot", "trace", "prod", "mean"},
               "math": {"sin", "cos", "tan", "atan", "atan2", "asin", "acos", "exp", "log"}}


def test_model_constants_use_no_blas_and_no_libm():
    found = []
    for name in _CONSTANT_MODULES:
        for node in ast.walk(ast.parse((PACKAGE / name).read_text(encoding="utf-8"))):
            if isinstance(node, ast.BinOp) and isinstance(node.op, ast.MatMult):
                found.append(f"{name}:{node.lineno}: @")
            elif (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name)
                  and node.attr in _DISPATCHED.get(node.value.id, ())):
                found.append(f"{name}:{node.lineno}: {node.value.id}.{node.attr}")
    assert not found, "use osc_codegen/arith.py instead: " + ", ".join(found)
