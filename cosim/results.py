"""Observers that record results, and the files they write.

Observers only read.  :class:`CsvRecorder` streams ``results.csv`` (a
``time`` column, then one column per recorded variable named
``component.variable``) in chunks while the run goes on, so a failed run keeps
every row computed before the failure.  :func:`write_mat` turns the CSV into a
MATLAB file; :class:`Results` loads a result folder for pandas-free analysis
and offers :meth:`Results.plot`.
"""

from __future__ import annotations

import csv
import json
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol, Sequence

import numpy as np

__all__ = ["Observer", "CsvRecorder", "MemoryRecorder", "Results", "write_mat", "write_summary"]


class Observer(Protocol):
    """Something that reads values after each recorded step."""

    def start(self, names: Sequence[str], units: Sequence[str]) -> None: ...

    def observe(self, time: float, values: np.ndarray) -> None: ...

    def finish(self) -> None: ...


class _Chunked:
    """Rows gathered in a preallocated block, handed on when it is full."""

    def __init__(self, chunk_rows: int):
        self.chunk_rows = chunk_rows
        self.block = np.empty((0, 0))
        self.n = 0

    def start(self, names: Sequence[str], units: Sequence[str]) -> None:
        self.names = list(names)
        self.units = list(units)
        width = len(self.names) + 1
        rows = self.chunk_rows or max(64, min(8192, (1 << 20) // (8 * width)))
        self.block = np.empty((rows, width))
        self.n = 0

    def observe(self, time: float, values: np.ndarray) -> None:
        row = self.block[self.n]
        row[0] = time
        row[1:] = values
        self.n += 1
        if self.n == self.block.shape[0]:
            self._flush()

    def _flush(self) -> None:
        raise NotImplementedError

    def finish(self) -> None:
        self._flush()


class CsvRecorder(_Chunked):
    """Streams rows to a CSV file.

    Parameters
    ----------
    path : Path
        The CSV file to write.
    chunk_rows : int, optional
        Rows held in memory between writes (default: about 1 MB worth).
    """

    def __init__(self, path: Path, chunk_rows: int = 0):
        super().__init__(chunk_rows)
        self.path = Path(path)
        self.rows_written = 0
        self._file = None

    def start(self, names: Sequence[str], units: Sequence[str]) -> None:
        super().start(names, units)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file = open(self.path, "w", newline="")
        csv.writer(self._file).writerow(["time"] + self.names)
        self._file.flush()

    def _flush(self) -> None:
        if self._file is None or self.n == 0:
            return
        np.savetxt(self._file, self.block[: self.n], delimiter=",", fmt="%.15g")
        self._file.flush()
        self.rows_written += self.n
        self.n = 0

    def finish(self) -> None:
        self._flush()
        if self._file is not None:
            self._file.close()
            self._file = None


class MemoryRecorder(_Chunked):
    """Keeps rows in memory (for the Python API)."""

    def __init__(self, chunk_rows: int = 0):
        super().__init__(chunk_rows)
        self._chunks: list[np.ndarray] = []

    def _flush(self) -> None:
        if self.n:
            self._chunks.append(self.block[: self.n].copy())
            self.n = 0

    def results(self) -> "Results":
        self._flush()
        width = len(self.names) + 1
        data = np.vstack(self._chunks) if self._chunks else np.empty((0, width))
        return Results(data[:, 0], data[:, 1:], self.names, self.units)


@dataclass
class Results:
    """Recorded time series.

    Attributes
    ----------
    time : ndarray
        Time, s, one entry per recorded row.
    data : ndarray
        Values, one column per variable.
    names : list of str
        Column names, ``component.variable``.
    units : list of str
        Unit of each column (empty when undeclared).
    """

    time: np.ndarray
    data: np.ndarray
    names: list[str]
    units: list[str]

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self.data[:, self.names.index(name)]
        except ValueError:
            raise KeyError(f"no recorded variable '{name}' (recorded: {', '.join(self.names[:8])}...)") from None

    def __contains__(self, name: str) -> bool:
        return name in self.names

    @classmethod
    def load(cls, folder: str | Path) -> "Results":
        """Read ``results.csv`` (and units from ``summary.json``) of a result folder."""
        folder = Path(folder)
        path = folder / "results.csv" if folder.is_dir() else folder
        with open(path, newline="") as f:
            reader = csv.reader(f)
            header = next(reader)
            has_rows = next(reader, None) is not None
        # a run that failed before its first row leaves the header alone (loadtxt would warn)
        data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2) if has_rows else np.empty((0, len(header)))
        units = [""] * (len(header) - 1)
        summary = path.parent / "summary.json"
        if summary.exists():
            try:
                umap = json.loads(summary.read_text()).get("units", {})
                units = [umap.get(n, "") for n in header[1:]]
            except (ValueError, OSError):
                pass
        return cls(data[:, 0], data[:, 1:], header[1:], units)

    def plot(self, folder: str | Path | None = None, max_per_axes: int = 6) -> list[Path]:
        """Plot every component's variables, one figure per component.

        Parameters
        ----------
        folder : Path, optional
            Where the PNG files go (default: do not save, return nothing).
        max_per_axes : int
            Variables drawn on one axes before a new one is started.

        Returns
        -------
        list of Path
            The PNG files written.
        """
        from .plotting import plot_results

        return plot_results(self, folder, max_per_axes)


def _mat_name(name: str) -> str:
    s = re.sub(r"[^A-Za-z0-9_]", "_", name).strip("_")
    s = re.sub(r"_+", "_", s)
    if not s or not s[0].isalpha():
        s = "v_" + s
    return s[:63]


def write_mat(results: Results, path: Path) -> Path:
    """Write results as a MATLAB ``.mat`` file.

    The file holds ``time`` (column), ``data`` (one column per variable),
    ``names`` (cell array of ``component.variable``) and, per component, a
    struct whose fields are its variables (``plant.q_1`` for ``plant.q[1]``).
    """
    from scipy.io import savemat

    content: dict = {
        "time": results.time.reshape(-1, 1),
        "data": results.data,
        "names": np.array(results.names, dtype=object),
        "units": np.array(results.units, dtype=object),
    }
    structs: dict[str, dict] = {}
    for i, name in enumerate(results.names):
        comp, _, var = name.partition(".")
        key = _mat_name(comp)
        if key in ("time", "data", "names", "units"):
            key = "c_" + key
        structs.setdefault(key, {})[_mat_name(var)] = results.data[:, i].reshape(-1, 1)
    content.update(structs)
    savemat(path, content, long_field_names=True, do_compression=True)
    return path


def write_summary(path: Path, summary: dict) -> Path:
    """Write ``summary.json`` atomically."""
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(summary, indent=2, default=str) + "\n")
    tmp.replace(path)
    return path
