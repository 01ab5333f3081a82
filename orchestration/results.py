# results.py - recorded co-simulation results, streamed to CSV as they are made
"""Results as columns: ``time`` first, then ``instance.variable``."""
import csv
from pathlib import Path

import numpy as np

from .safe_io import PathLike

__all__ = ["Results", "CsvRecorder", "read_csv"]


class Results:
    """A table of recorded values; ``results["plant.X"]`` is a column (ndarray)."""

    def __init__(self, names, rows):
        self.names = list(names)
        self.data = np.asarray(rows, dtype=float).reshape(-1, len(self.names))
        self._index = {n: i for i, n in enumerate(self.names)}

    def __getitem__(self, name):
        try:
            return self.data[:, self._index[name]]
        except KeyError:
            raise KeyError(f"no column {name!r}; columns are {', '.join(self.names)}") from None

    def __contains__(self, name):
        return name in self._index

    def __len__(self):
        return self.data.shape[0]

    @property
    def time(self):
        """The communication points [s]."""
        return self["time"]


class CsvRecorder:
    """Collects rows and writes each to the CSV at once, so a failed run keeps what it has."""

    def __init__(self, names, path=None):
        self.names = list(names)
        self.rows = []
        self._file = None
        if path is not None:
            path = Path(path)
            path.parent.mkdir(parents=True, exist_ok=True)
            self._file = open(path, "w", newline="")
            self._writer = csv.writer(self._file)
            self._writer.writerow(self.names)

    def record(self, row):
        """Append one row (same order as names)."""
        self.rows.append(row)
        if self._file is not None:
            # repr of a float round-trips exactly, which makes runs comparable bit for bit
            self._writer.writerow([repr(float(v)) for v in row])
            self._file.flush()

    def close(self):
        """Close the CSV file."""
        if self._file is not None:
            self._file.close()
            self._file = None

    def results(self):
        """The rows so far as :class:`Results`."""
        return Results(self.names, self.rows)


def read_csv(path: PathLike) -> Results:
    """Read a CSV written by :class:`CsvRecorder` back into :class:`Results`."""
    with open(path, newline="") as f:
        reader = csv.reader(f)
        names = next(reader)
        rows = [[float(v) for v in row] for row in reader]
    return Results(names, rows)
