"""Rewrite the golden files: ``python tests/update_golden.py`` (the one way to update them).

Regenerates generated/ for every reference robot and docs/api.md from the function
catalogue; review ``git diff generated/ docs/api.md`` before committing.
"""

from __future__ import annotations

import sys
from pathlib import Path

from osc_codegen.catalog import api_reference
from osc_codegen.cli import main
from osc_codegen.examples import GOLDEN

REPO = Path(__file__).resolve().parent.parent

if __name__ == "__main__":
    for robot in GOLDEN:
        code = main(["--example", robot, "--out", str(REPO / "generated" / robot), "--quiet"])
        if code:
            sys.exit(code)
    (REPO / "docs" / "api.md").write_text(api_reference(), encoding="utf-8")
