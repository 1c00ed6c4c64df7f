"""Tests of pliant.files: atomic writes through temporary names unique to each call."""

from __future__ import annotations

from pathlib import Path

import pytest

from pliant import files


def test_atomic_replaces_the_file_and_leaves_nothing_else(tmp_path: Path) -> None:
    path = tmp_path / "deep" / "out.txt"
    with files.atomic(path) as partial:
        assert partial.parent == path.parent and partial.name.startswith(".out.txt.")
        partial.write_text("new", encoding="utf-8")
        assert not path.exists()  # nothing under the final name until the block ends
    assert path.read_text(encoding="utf-8") == "new"
    assert sorted(p.name for p in path.parent.iterdir()) == ["out.txt"]


def test_an_interrupted_write_keeps_the_old_file(tmp_path: Path) -> None:
    path = tmp_path / "out.txt"
    path.write_text("old", encoding="utf-8")
    with pytest.raises(KeyboardInterrupt), files.atomic(path) as partial:
        partial.write_text("half", encoding="utf-8")
        raise KeyboardInterrupt
    assert path.read_text(encoding="utf-8") == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.txt"]


def test_temporary_names_are_unique_and_keep_the_suffix(tmp_path: Path) -> None:
    names = {files.temporary_sibling(tmp_path / "a.npz", ".tmp.npz") for _ in range(100)}
    assert len(names) == 100
    assert all(name.name.endswith(".tmp.npz") and name.name.startswith(".") for name in names)
