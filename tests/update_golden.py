"""Rewrite the golden files: ``python tests/update_golden.py`` (the one way to update them).

Regenerates generated/ for every reference robot (and each variant folder) and docs/api.md from the function
catalogue; review ``git diff generated/ docs/api.md`` before committing.
"""

from __future__ import annotations

import sys
from pathlib import Path

from osc_codegen.catalog import api_reference
from osc_codegen.cli import main
from osc_codegen.examples import GOLDEN, GOLDEN_VARIANTS

REPO = Path(__file__).resolve().parent.parent

if __name__ == "__main__":
    for robot in GOLDEN:
        code = main(["--example", robot, "--out", str(REPO / "generated" / robot), "--quiet"])
        if code:
            sys.exit(code)
    for folder, (robot, options) in GOLDEN_VARIANTS.items():
        code = main(["--example", robot, *options, "--out", str(REPO / "generated" / folder), "--quiet"])
        if code:
            sys.exit(code)
    (REPO / "docs" / "api.md").write_text(api_reference(), encoding="utf-8")
