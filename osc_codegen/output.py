"""Writing a generated folder: the only code that touches the output directory.

The folder is written atomically: every file goes into a fresh temporary folder
beside the target, which is then renamed into place, so an interrupted run
leaves the previous output as it was.
"""

from __future__ import annotations

import difflib
import os
import shutil
import tempfile
from pathlib import Path

from .errors import OutputError


def write_folder(target: Path, files: dict[str, str]) -> None:
    """Replace ``target`` by a folder holding exactly ``files`` (name → text)."""
    for name in files:
        if Path(name).name != name or name in ("", ".", ".."):
            raise OutputError(f"refusing to write '{name}': not a plain file name")
    if target.is_symlink():
        raise OutputError(f"{target}: is a symbolic link; refusing to replace it")
    if target.exists() and not target.is_dir():
        raise OutputError(f"{target}: exists and is not a folder")
    parent = target.parent
    parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{target.name}.", dir=parent))
    try:
        for name, text in sorted(files.items()):
            with open(staging / name, "w", encoding="utf-8", newline="\n") as handle:
                handle.write(text)
        os.chmod(staging, 0o755)
        if target.exists():
            retired = Path(tempfile.mkdtemp(prefix=f".{target.name}.old.", dir=parent))
            os.rename(target, retired / target.name)
            os.rename(staging, target)
            shutil.rmtree(retired)
        else:
            os.rename(staging, target)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise


def diff_folder(target: Path, files: dict[str, str]) -> str:
    """A unified diff from the folder on disk to ``files``; empty when they are the same."""
    on_disk = {}
    if target.is_dir():
        on_disk = {p.name: p for p in sorted(target.iterdir()) if p.is_file() and not p.name.startswith(".")}
    chunks = []
    for name in sorted(set(on_disk) | set(files)):
        old = on_disk[name].read_text(encoding="utf-8", errors="replace") if name in on_disk else ""
        new = files.get(name, "")
        if old != new:
            chunks.extend(difflib.unified_diff(
                old.splitlines(keepends=True), new.splitlines(keepends=True),
                f"{target}/{name}" if name in on_disk else "/dev/null",
                f"{target}/{name} (regenerated)" if name in files else "/dev/null",
            ))
    return "".join(chunks)
