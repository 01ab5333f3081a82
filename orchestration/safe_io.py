# safe_io.py - files that are whole or absent: atomic replacement, a row log, staged and scratch folders
"""Writing results so that a crash, a kill -9 or an error never leaves a half-written file in place.

* :func:`atomic_output` yields a temporary path beside the target; on success the file
  is fsynced and renamed over the target (a rename is atomic on POSIX), on error it is
  removed, and the old file, if any, is untouched.
* :class:`RowLog` appends one JSON line per finished run, flushed and fsynced, so that
  every row reported done survives a crash of the process; :func:`read_row_log` reads it
  back (the last row of an index wins; a torn last line is ignored).
* :class:`Staging` is a folder beside an output folder: a command writes there and moves
  its files in only when it has succeeded.
* :func:`redirected_tempdir` sends :mod:`tempfile`'s folders (FMU and SSP extractions)
  into a folder of ours, which is removed as a whole.
"""
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
import json
import math
import os
from pathlib import Path
import shutil
import tempfile
from typing import Optional, Union

import numpy as np

__all__ = ["atomic_output", "atomic_write_text", "remove_partials", "RowLog", "read_row_log", "rows_equal",
           "Staging", "redirected_tempdir", "PathLike"]

PathLike = Union[str, os.PathLike]
PARTIAL = ".partial"     # the mark of a temporary file that atomic_output has not yet renamed


def _fsync_dir(folder):
    fd = os.open(folder, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


@contextmanager
def atomic_output(path: PathLike) -> Iterator[Path]:
    """Yield a temporary path to write ``path`` through: renamed over it on success, removed on error.

    The temporary file is in the same folder (a rename does not cross file systems) and
    keeps the extension, so that writers which look at it (matplotlib) write the same format.
    """
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=f"{PARTIAL}{path.suffix}", dir=path.parent)
    os.close(fd)
    try:
        yield Path(tmp)
        fd = os.open(tmp, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
        os.replace(tmp, path)
        _fsync_dir(path.parent)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def atomic_write_text(path: PathLike, text: str) -> Path:
    """Write ``text`` to ``path`` atomically (see :func:`atomic_output`)."""
    with atomic_output(path) as tmp:
        tmp.write_text(text)
    return Path(path)


def remove_partials(folder: PathLike) -> None:
    """Remove the temporary files an interrupted :func:`atomic_output` left in ``folder``."""
    for p in Path(folder).glob(f".*{PARTIAL}*"):
        p.unlink(missing_ok=True)


def _plain(value):
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"a row value of type {type(value).__name__} cannot be stored")


class RowLog:
    """An append-only file of rows, one JSON object a line, each flushed and fsynced as written.

    Floats are written as ``repr`` (NaN and infinities as JSON's extensions), so a row reads
    back bit for bit.  A torn last line (the process died while writing it) is cut off
    before the first new row is appended.
    """

    def __init__(self, path: PathLike):
        self.path = Path(path)
        if self.path.exists():
            data = self.path.read_bytes()
            end = data.rfind(b"\n") + 1
            if end != len(data):
                with open(self.path, "r+b") as f:
                    f.truncate(end)
        self._file = open(self.path, "a", encoding="utf-8")

    def append(self, row: dict) -> None:
        """Append one row (a dict of numbers, strings, booleans and lists) and make it durable."""
        self._file.write(json.dumps(row, default=_plain) + "\n")
        self._file.flush()
        os.fsync(self._file.fileno())

    def close(self) -> None:
        """Close the file."""
        self._file.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def read_row_log(path: PathLike, key: str = "index") -> dict:
    """The rows of a :class:`RowLog` file: {row[key]: row}, the last row of a key winning.

    A last line without its newline is a row that was being written when the process
    died, and is ignored; any other line that does not parse is an error.
    """
    path = Path(path)
    rows = {}
    if not path.exists():
        return rows
    lines = path.read_text(encoding="utf-8").split("\n")
    for number, line in enumerate(lines[:-1], 1):   # the part after the last newline is torn or empty
        try:
            row = json.loads(line)
        except json.JSONDecodeError as exc:
            raise ValueError(f"{path}, line {number}: not a row ({exc})") from None
        rows[row[key]] = row
    return rows


def rows_equal(a: dict, b: dict, ignore: Iterable[str] = ()) -> bool:
    """Whether two rows hold the same values (NaN equal to NaN), apart from the ``ignore`` keys."""
    keys = (set(a) | set(b)) - set(ignore)

    def same(x, y):
        return x == y or (isinstance(x, float) and isinstance(y, float) and math.isnan(x) and math.isnan(y))
    return all(same(a.get(k), b.get(k)) for k in keys)


class Staging:
    """A fresh folder beside ``out_dir`` that a command writes into before its results are trusted.

    :meth:`commit` moves every entry into ``out_dir`` (replacing entries of the same name)
    and removes the staging folder; :meth:`discard` removes it with all it holds.
    """

    def __init__(self, out_dir: PathLike):
        self.out_dir = Path(out_dir)
        self.out_dir.parent.mkdir(parents=True, exist_ok=True)
        # absolute: FMU resource locations are file URIs
        self.path = Path(tempfile.mkdtemp(prefix=f".{self.out_dir.name}.staging-",
                                          dir=self.out_dir.parent.resolve()))

    def commit(self, into: Optional[PathLike] = None) -> list:
        """Move the staged entries into ``into`` (default ``out_dir``); returns their new paths."""
        into = Path(into or self.out_dir)
        into.mkdir(parents=True, exist_ok=True)
        moved = []
        for entry in sorted(self.path.iterdir()):
            target = into / entry.name
            if target.is_dir() and not target.is_symlink():
                shutil.rmtree(target)
            os.replace(entry, target)
            moved.append(target)
        self.discard()
        return moved

    def discard(self) -> None:
        """Remove the staging folder and what is left in it."""
        shutil.rmtree(self.path, ignore_errors=True)


@contextmanager
def redirected_tempdir(folder: PathLike) -> Iterator[Path]:
    """Point :mod:`tempfile` at ``folder`` (created) while the block runs, then back."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    old = tempfile.tempdir
    tempfile.tempdir = str(folder)
    try:
        yield folder
    finally:
        tempfile.tempdir = old
