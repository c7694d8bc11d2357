"""Output folders and files: checked before any work, written atomically, never mixed.

A solve writes ``plan.json``, ``topview.png``, ``plan.html`` and, last, ``report.json`` into one
folder.  :func:`prepare_out_dir` checks that folder at the door (not a file, writable, holding
nothing but the outputs of an earlier run unless forced) and removes the earlier outputs, so a
folder never holds files of two runs.  :func:`atomic_path` gives writers a temporary name in the
same folder and renames it into place only when the file is complete, so a killed run or a full
disk never leaves a torn file.
"""

from __future__ import annotations

import contextlib
import os
import re
from collections.abc import Iterator
from pathlib import Path

from tamp_chairs.errors import InputError

__all__ = [
    "OUTPUT_FILES",
    "atomic_path",
    "default_out_dir",
    "ensure_folder",
    "prepare_out_dir",
    "safe_name",
]

#: The files a solve writes (``report.json`` last).
OUTPUT_FILES = ("plan.json", "topview.png", "plan.html", "report.json")

_UNSAFE = re.compile(r"[^A-Za-z0-9._+-]+")
_TEMP = re.compile(r"^\.[a-z]+\.\d+\.tmp\.[a-z]+$")  # what atomic_path leaves when killed


def safe_name(name: str, fallback: str = "run") -> str:
    """``name`` made safe as one folder name: letters, digits and ``._+-`` only, no leading
    dot, at most 100 characters (``../../x`` gives ``x``)."""
    cleaned = _UNSAFE.sub("_", name).strip("._-")[:100]
    return cleaned or fallback


def default_out_dir(name: str, seed: int, root: str | Path = "runs") -> Path:
    """The default output folder of a solve: ``runs/<name>-seed<seed>`` with ``name`` made
    safe (see :func:`safe_name`)."""
    return Path(root) / f"{safe_name(name, 'domain')}-seed{seed}"


def ensure_folder(path: str | Path) -> Path:
    """The output folder ``path``, created if needed, checked before any work.

    Raises:
        InputError: ``path`` is a file (or lies below one), cannot be created or written.
    """
    out = Path(path)
    where = str(out)
    if out.exists() and not out.is_dir():
        raise InputError("--out is a file, expected a folder", file=where)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(
            f"cannot create the output folder: {exc.strerror or exc}", file=where
        ) from None
    if not os.access(out, os.W_OK | os.X_OK):
        raise InputError("the output folder is not writable", file=where)
    return out


def prepare_out_dir(path: str | Path, *, force: bool = False) -> Path:
    """Check the output folder ``path`` before any work and empty it of earlier outputs.

    The folder is created if needed.  A folder that holds files other than
    :data:`OUTPUT_FILES` is refused unless ``force`` (the files stay; only outputs are
    replaced).

    Raises:
        InputError: ``path`` is a file, cannot be created or written, or holds other files.
    """
    out = ensure_folder(path)
    where = str(out)
    names = [p.name for p in out.iterdir()]
    others = sorted(n for n in names if n not in OUTPUT_FILES and not _TEMP.match(n))
    if others and not force:
        shown = ", ".join(others[:3]) + (", ..." if len(others) > 3 else "")
        raise InputError(
            f"the output folder holds other files ({shown}); choose another --out or pass "
            "--force to write beside them",
            file=where,
        )
    for name in (*OUTPUT_FILES, *(n for n in names if _TEMP.match(n))):
        target = out / name
        try:
            if target.is_dir():
                raise InputError(f"{name} in the output folder is a folder", file=where)
            target.unlink(missing_ok=True)
        except OSError as exc:
            raise InputError(
                f"cannot remove the earlier {name}: {exc.strerror}", file=where
            ) from None
    return out


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """A temporary path beside ``path`` (same suffix) to write to; renamed to ``path`` when the
    block ends without an exception, removed otherwise."""
    target = Path(path)
    tmp = target.with_name(f".{target.stem}.{os.getpid()}.tmp{target.suffix}")
    try:
        yield tmp
        with open(tmp, "rb") as f:
            os.fsync(f.fileno())
        os.replace(tmp, target)
    finally:
        tmp.unlink(missing_ok=True)
