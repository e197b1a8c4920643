"""Regenerate generated/ for every reference robot: ``python tests/update_golden.py``."""

from __future__ import annotations

import sys
from pathlib import Path

from osc_codegen.cli import main
from osc_codegen.examples import GOLDEN

REPO = Path(__file__).resolve().parent.parent

if __name__ == "__main__":
    for robot in GOLDEN:
        code = main(["--example", robot, "--out", str(REPO / "generated" / robot)])
        if code:
            sys.exit(code)
