"""The per-trial journal of a run: one JSON record (and one ``.npz``) per finished trial.

A journal folder holds one record per trial under the trial's name, a relative path without
suffix (``drawer-3``, or ``gated/drawer-0007`` for a benchmark's method folders)::

    <folder>/<name>.json           the record: the trial's description, its result, its tags
    <folder>/<name>.npz            its time series (TrialResult.save_series)

A protocol run directory (``pliant reproduce``) lays it out as::

    out_dir/protocol.json          the plan: its description and the names of its trials
    out_dir/trials/<name>.json     one record per finished trial, <name> = <device>-<index>
    out_dir/trials/<name>.npz      its time series

Every file is written atomically (:func:`pliant.files.atomic`: a temporary file of its own in
the same directory, then ``os.replace``), so an interrupted run leaves only whole records: a
record on disk is a trial that finished. Non-finite floats are stored as ``null`` so that the
files are strict JSON.

A run holds its journal folder locked (:func:`locked`): a second run on the same folder is
refused at once instead of doing the same trials again.
"""

from __future__ import annotations

import fcntl
import json
import math
import os
import zipfile
import zlib
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from pliant import files
from pliant.errors import ParameterError

PLAN_FILE = "protocol.json"
TRIALS_DIR = "trials"
LOCK_FILE = ".lock"
"""The file of a journal folder that the run using it holds locked (:func:`locked`)."""
ERROR = "error"
"""Outcome of a trial whose set-up or run raised (e.g. a PlacementError); not a sim outcome."""


def trial_name(device: str, index: int) -> str:
    """The journal name of trial ``index`` of ``device``: ``"<device>-<index>"``."""
    return f"{device}-{index}"


def check_name(name: str) -> str:
    """``name`` checked as a journal name: ``/``-separated file names, none empty or a dot name.

    Raises ParameterError otherwise (so that no record lands outside its journal folder).
    """
    parts = name.split("/") if isinstance(name, str) else [""]
    if any(not part or part in (".", "..") or os.sep in part or "\\" in part for part in parts):
        raise ParameterError(
            f"trial names must be '/'-separated non-empty file names, got {name!r}"
        )
    return name


def record_file(folder: Path, name: str) -> Path:
    """Path of the JSON record of trial ``name`` in the journal folder ``folder``."""
    return folder / f"{check_name(name)}.json"


def series_file(folder: Path, name: str) -> Path:
    """Path of the time series (``.npz``) of trial ``name`` in the journal folder ``folder``."""
    return folder / f"{check_name(name)}.npz"


def record_path(out_dir: Path, name: str) -> Path:
    """Path of the JSON record of trial ``name`` in the protocol run directory ``out_dir``."""
    return record_file(out_dir / TRIALS_DIR, name)


def series_path(out_dir: Path, name: str) -> Path:
    """Path of the time series of trial ``name`` in the protocol run directory ``out_dir``."""
    return series_file(out_dir / TRIALS_DIR, name)


@contextmanager
def locked(folder: Path) -> Iterator[None]:
    """Hold the journal folder ``folder`` for this run; another run on it is refused.

    An exclusive, non-blocking ``fcntl.flock`` on ``folder/.lock`` (created with the folder),
    which holds the pid of its holder for the message. The kernel drops the lock when the
    holder's process ends, however it ends (SIGKILL included): a lock file left behind by a
    dead run is stale and the next run simply takes it over. The file itself is never deleted
    (deleting it would let two runs lock two different files).

    Raises:
        ParameterError: another process holds ``folder``.
    """
    folder.mkdir(parents=True, exist_ok=True)
    with open(folder / LOCK_FILE, "a+", encoding="utf-8") as handle:
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            handle.seek(0)
            holder = handle.read().strip() or "unknown"
            raise ParameterError(
                f"{folder} is in use by another run (pid {holder}): wait for it to end or "
                "choose another output directory"
            ) from None
        handle.truncate(0)
        handle.write(f"{os.getpid()}\n")
        handle.flush()
        yield


def json_ready(value: Any) -> Any:
    """``value`` with numpy scalars and arrays as Python values and non-finite floats as None."""
    if isinstance(value, Mapping):
        return {str(key): json_ready(item) for key, item in value.items()}
    if isinstance(value, np.ndarray) and value.ndim == 0:
        return json_ready(value.item())
    if isinstance(value, list | tuple | np.ndarray):
        return [json_ready(item) for item in value]
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, float | np.floating):
        return float(value) if math.isfinite(value) else None
    return value


def write_json(path: Path, data: Mapping[str, Any]) -> Path:
    """Write ``data`` as indented JSON to ``path``, atomically; returns ``path``."""
    return write_text(path, json.dumps(json_ready(data), indent=2, allow_nan=False) + "\n")


def write_text(path: Path, text: str) -> Path:
    """Write ``text`` to ``path`` (UTF-8), atomically; returns ``path``."""
    with files.atomic(path) as partial:
        partial.write_text(text, encoding="utf-8")
    return path


def read_json(path: Path) -> dict[str, Any]:
    """A JSON object from ``path``; a damaged file raises ParameterError naming it."""
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as error:
        raise ParameterError(f"{path}: not a valid JSON file ({error})") from None
    if not isinstance(data, dict):
        raise ParameterError(f"{path}: expected a JSON object, got {type(data).__name__}")
    return data


def series_intact(path: Path) -> bool:
    """Whether the series file ``path`` is there and whole.

    An ``.npz`` is a zip archive: every member is read and checked against its CRC, so a
    truncated, cut or altered file is found (not one rewritten whole by someone else).
    """
    try:
        with zipfile.ZipFile(path) as archive:
            return archive.testzip() is None
    except (OSError, EOFError, zipfile.BadZipFile, zlib.error):
        return False


def read_folder(folder: Path, required: Sequence[str]) -> list[dict[str, Any]]:
    """Every record (``*.json``) directly in ``folder``, by file name; none if it is missing.

    A record without one of the ``required`` keys raises ParameterError naming the folder.
    """
    paths = sorted(folder.glob("*.json")) if folder.is_dir() else []
    records = [read_json(path) for path in paths]
    for record in records:
        for key in required:
            if key not in record:
                raise ParameterError(f"{folder}: a trial record lacks the key '{key}'")
    return records


def read_records(out_dir: Path) -> list[dict[str, Any]]:
    """Every trial record of the protocol run directory ``out_dir``, by device then index."""
    records = read_folder(out_dir / TRIALS_DIR, ("device", "index", "spec", "result"))
    return sorted(records, key=lambda record: (record["device"], record["index"]))
