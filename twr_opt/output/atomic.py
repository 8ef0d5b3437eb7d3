"""Writing files so that a reader never sees half of them.

Two forms, one rule (write aside, then ``os.replace``, same file system):

- ``atomic_write``: one file, written into a hidden sibling and renamed over
  the target; readers see the old file or the new one.
- ``write_files``: a set of files, all or nothing. Every file is first
  written into a temporary sibling directory of ``DIR``; only when all of
  them succeeded is ``DIR`` created (if needed) and are the files moved into
  it. A failure on the way removes the temporary directory and leaves
  ``DIR`` as it was. Should a move itself fail (a file-system error), the
  files already moved that were new are removed again; files of an earlier
  run that were already replaced cannot be restored.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Callable
from pathlib import Path

__all__ = ["atomic_write", "write_files", "check_out_dir"]


def atomic_write(path: str | Path, write: Callable, mode: str = "w") -> None:
    """Write ``path`` through ``write(file)`` (a file object opened with ``mode``)
    into a sibling, then rename it over ``path``."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        with open(tmp, mode, **({"newline": ""} if "b" not in mode else {})) as f:
            write(f)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def check_out_dir(out_dir: str | Path) -> Path:
    """``DIR`` must be a directory or not exist yet (ValueError otherwise)."""
    out_dir = Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise ValueError(f"output path {out_dir} exists and is not a directory")
    return out_dir


def write_files(out_dir: str | Path, writers: dict[str, Callable[[Path], None]]) -> list[Path]:
    """Write a set of files into ``out_dir``, all or nothing (module notes).

    ``writers`` maps each file name to a callable that writes that file at
    the path it is given (a temporary one), in the order given. Returns the
    paths in ``out_dir``.
    """
    out_dir = check_out_dir(out_dir)
    for name in writers:
        if not name or Path(name).name != name:
            raise ValueError(f"file names must be plain names inside the output directory, got {name!r}")
    parent = out_dir.resolve().parent
    parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.", suffix=".partial", dir=parent))
    try:
        for name, write in writers.items():
            write(staging / name)
        _move_all(staging, out_dir, list(writers))
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return [out_dir / n for n in writers]


def _move_all(staging: Path, out_dir: Path, names: list[str]) -> None:
    created_dir = not out_dir.exists()
    out_dir.mkdir(exist_ok=True)
    moved_new = []
    try:
        for name in names:
            target = out_dir / name
            existed = target.exists()
            os.replace(staging / name, target)
            if not existed:
                moved_new.append(target)
    except OSError:
        for target in moved_new:
            target.unlink(missing_ok=True)
        if created_dir:
            try:
                out_dir.rmdir()  # only if empty: never remove what others put there
            except OSError:
                pass
        raise
