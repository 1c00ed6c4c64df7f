"""Atomic file writes, shared by every package: a whole file or none, whoever else writes.

A file is written under a temporary name of its own in the same folder (unique to the call:
process, thread and host alike, so two writers of one path never share it) and renamed onto
its final name with ``os.replace`` once complete, so a reader sees the old file or the new one,
never a part. A write that fails or is interrupted deletes its temporary file.
"""

from __future__ import annotations

import os
import uuid
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path


def temporary_sibling(path: Path, suffix: str = ".tmp") -> Path:
    """A hidden name next to ``path``, unique to this call, ending in ``suffix``.

    The suffix lets writers that choose their format by the extension (``.npz``, ``.mp4``)
    write to it; the name starts with a dot so that globs such as ``*.json`` skip it.
    """
    return path.with_name(f".{path.name}.{uuid.uuid4().hex}{suffix}")


@contextmanager
def atomic(path: str | os.PathLike[str], suffix: str = ".tmp") -> Iterator[Path]:
    """Yield a temporary path to write; on leaving the block it replaces ``path``.

    The folder of ``path`` is created if needed. If the block raises (an interrupt included),
    the temporary file is deleted and ``path`` is left as it was.
    """
    final = Path(path)
    final.parent.mkdir(parents=True, exist_ok=True)
    partial = temporary_sibling(final, suffix)
    try:
        yield partial
        os.replace(partial, final)
    except BaseException:
        partial.unlink(missing_ok=True)
        raise
