"""Rewrite the golden files: ``python tests/update_golden.py`` (the one way to update them).

Regenerates generated/ for every reference robot (and each variant folder) and docs/api.md from the function
catalogue; review ``git diff generated/ docs/api.md`` before committing. With ``--check`` it writes nothing and
exits 1 naming every folder that regenerating would change (test_reproducible.py runs it under other BLAS
kernels, as a user's CI on another processor would).
"""

from __future__ import annotations

import sys
from pathlib import Path

from osc_codegen.catalog import api_reference
from osc_codegen.cli import main
from osc_codegen.examples import GOLDEN, GOLDEN_VARIANTS

REPO = Path(__file__).resolve().parent.parent


def golden_commands() -> dict[str, list[str]]:
    """Each golden folder and the command line that makes it."""
    commands = {robot: ["--example", robot] for robot in GOLDEN}
    commands.update({folder: ["--example", robot, *options] for folder, (robot, options) in GOLDEN_VARIANTS.items()})
    return {folder: [*args, "--out", str(REPO / "generated" / folder), "--quiet"] for folder, args in commands.items()}


if __name__ == "__main__":
    check = sys.argv[1:] == ["--check"]
    failed = [folder for folder, args in golden_commands().items() if main(args + (["--check"] if check else []))]
    if failed:
        print(f"{'differ' if check else 'failed'}: {', '.join(failed)}", file=sys.stderr)
        sys.exit(1)
    if not check:
        (REPO / "docs" / "api.md").write_text(api_reference(), encoding="utf-8")
