"""Tests of pliant.experiments.journal: atomic writes, strict JSON, safe names, reading back."""

from __future__ import annotations

import json
import math
import re
import threading
from pathlib import Path

import numpy as np
import pytest

from pliant.errors import ParameterError
from pliant.experiments import journal


def files(folder: Path) -> list[str]:
    """Every entry of ``folder``, hidden ones (temporary files) included."""
    return sorted(path.name for path in folder.iterdir())


# ----------------------------------------------------------------------------- atomic writes


def test_write_json_replaces_the_record_and_leaves_nothing_else(tmp_path: Path) -> None:
    path = tmp_path / "sub" / "dir" / "record.json"  # parents are created
    assert journal.write_json(path, {"a": 1, "b": [np.float64(0.5)]}) == path
    assert json.loads(path.read_text(encoding="utf-8")) == {"a": 1, "b": [0.5]}
    assert path.read_text(encoding="utf-8").endswith("}\n")
    journal.write_json(path, {"a": 2})
    assert json.loads(path.read_text(encoding="utf-8")) == {"a": 2}
    assert files(path.parent) == ["record.json"]


def test_a_record_that_fails_to_serialise_keeps_the_old_one(tmp_path: Path) -> None:
    path = tmp_path / "record.json"
    journal.write_json(path, {"outcome": "opened"})
    before = path.read_bytes()
    # the failure comes after the first keys have been serialised
    bad = {"outcome": "timeout", "metrics": {"a": 1.0}, "z": object()}
    with pytest.raises(TypeError):
        journal.write_json(path, bad)
    assert path.read_bytes() == before
    assert files(tmp_path) == ["record.json"]


def test_text_that_fails_to_be_written_keeps_the_old_file(tmp_path: Path) -> None:
    path = tmp_path / "summary.md"
    journal.write_text(path, "old table\n")
    with pytest.raises(UnicodeEncodeError):
        journal.write_text(path, "new table " * 1000 + "\ud800")  # not encodable in UTF-8
    assert path.read_text(encoding="utf-8") == "old table\n"
    assert files(tmp_path) == ["summary.md"]
    with pytest.raises(UnicodeEncodeError):
        journal.write_text(tmp_path / "new.md", "\ud800")  # no old file: none at all
    assert files(tmp_path) == ["summary.md"]


def test_write_text_is_utf8(tmp_path: Path) -> None:
    path = journal.write_text(tmp_path / "t.md", "f⊥ – 5 N\n")
    assert path.read_bytes() == "f⊥ – 5 N\n".encode()


# ----------------------------------------------------------------------------- strict JSON


def test_json_ready_turns_numpy_into_python_values() -> None:
    value = {
        "f": np.float64(1.5),
        "f32": np.float32(0.25),
        "i": np.int64(3),
        "b": np.bool_(True),
        "matrix": np.array([[1, 2], [3, 4]]),
        "tuple": (1, np.float64(2.0)),
        7: "int key",
        "plain": [None, "text", True, 4, 0.5],
    }
    ready = journal.json_ready(value)
    assert ready == {
        "f": 1.5,
        "f32": 0.25,
        "i": 3,
        "b": True,
        "matrix": [[1, 2], [3, 4]],
        "tuple": [1, 2.0],
        "7": "int key",
        "plain": [None, "text", True, 4, 0.5],
    }
    assert type(ready["f"]) is float and type(ready["f32"]) is float
    assert type(ready["i"]) is int and type(ready["b"]) is bool
    assert all(type(x) is int for row in ready["matrix"] for x in row)
    assert json.loads(json.dumps(ready, allow_nan=False)) == ready


def test_json_ready_stores_non_finite_floats_as_null() -> None:
    value = {
        "nan": math.nan,
        "inf": math.inf,
        "neg": -np.inf,
        "np_nan": np.float32("nan"),
        "array": np.array([1.0, np.nan, np.inf]),
        "nested": [{"x": (math.nan,)}],
    }
    ready = journal.json_ready(value)
    assert ready == {
        "nan": None,
        "inf": None,
        "neg": None,
        "np_nan": None,
        "array": [1.0, None, None],
        "nested": [{"x": [None]}],
    }
    text = json.dumps(ready, allow_nan=False)  # strict JSON: no NaN, no Infinity
    assert "NaN" not in text and "Infinity" not in text


def test_write_json_writes_strict_json(tmp_path: Path) -> None:
    path = journal.write_json(tmp_path / "r.json", {"x": math.nan, "y": np.array([np.inf, 2.0])})
    text = path.read_text(encoding="utf-8")
    assert "NaN" not in text and "Infinity" not in text
    assert json.loads(text) == {"x": None, "y": [None, 2.0]}


@pytest.mark.parametrize(
    ("value", "expected"),
    [(np.array(2.5), 2.5), (np.array(3), 3), (np.array(True), True), (np.array(np.nan), None)],
    ids=["float", "int", "bool", "nan"],
)
def test_json_ready_turns_a_0d_array_into_its_value(value: np.ndarray, expected: object) -> None:
    ready = journal.json_ready({"x": value})
    assert ready == {"x": expected} and type(ready["x"]) is type(expected)
    assert json.loads(json.dumps(ready, allow_nan=False)) == ready


# ----------------------------------------------------------------------------- names


@pytest.mark.parametrize("name", ["drawer-3", "gated/drawer-0007", "a.b", "..a", "a/b/c"])
def test_check_name_accepts_relative_file_names(name: str) -> None:
    assert journal.check_name(name) == name
    assert journal.record_file(Path("j"), name) == Path("j") / f"{name}.json"
    assert journal.series_file(Path("j"), name) == Path("j") / f"{name}.npz"


@pytest.mark.parametrize(
    "name",
    ["", ".", "..", "../x", "a/../../x", "x/..", "a//b", "a/", "/abs", "/", "a\\b", "C:\\x"],
)
def test_check_name_rejects_names_that_leave_the_folder(name: str) -> None:
    with pytest.raises(ParameterError, match="trial names must be"):
        journal.check_name(name)
    with pytest.raises(ParameterError, match="trial names must be"):
        journal.record_file(Path("j"), name)
    with pytest.raises(ParameterError, match="trial names must be"):
        journal.series_file(Path("j"), name)


@pytest.mark.parametrize("name", [None, 3, b"drawer-0", ["drawer-0"], Path("drawer-0")])
def test_check_name_rejects_non_strings(name: object) -> None:
    with pytest.raises(ParameterError, match="trial names must be"):
        journal.check_name(name)  # type: ignore[arg-type]


def test_protocol_names_and_paths() -> None:
    assert journal.trial_name("drawer", 3) == "drawer-3"
    out = Path("run")
    assert journal.record_path(out, "drawer-3") == out / "trials" / "drawer-3.json"
    assert journal.series_path(out, "drawer-3") == out / "trials" / "drawer-3.npz"
    with pytest.raises(ParameterError):
        journal.record_path(out, "../protocol")


# ----------------------------------------------------------------------------- reading back


def test_read_json_names_a_damaged_file(tmp_path: Path) -> None:
    path = journal.write_json(tmp_path / "r.json", {"a": [1, 2]})
    assert journal.read_json(path) == {"a": [1, 2]}
    for name, content in [
        ("cut.json", b'{"a": [1, '),  # an interrupted writer without atomic writes
        ("empty.json", b""),
        ("binary.json", b"\xff\xfe\x00{"),
    ]:
        damaged = tmp_path / name
        damaged.write_bytes(content)
        with pytest.raises(ParameterError, match=re.escape(str(damaged))):
            journal.read_json(damaged)
    listed = tmp_path / "list.json"
    listed.write_text("[1, 2]")
    with pytest.raises(ParameterError, match=re.escape(str(listed)) + ".*JSON object"):
        journal.read_json(listed)


def test_read_folder_reads_records_by_file_name_and_requires_keys(tmp_path: Path) -> None:
    assert journal.read_folder(tmp_path / "missing", ("a",)) == []
    for name in ("b", "a", "c"):
        journal.write_json(tmp_path / f"{name}.json", {"name": name, "key": 1})
    (tmp_path / "b.npz").write_bytes(b"not a record")
    journal.write_json(tmp_path / "sub" / "d.json", {"name": "d"})  # not directly in folder
    records = journal.read_folder(tmp_path, ("name", "key"))
    assert [record["name"] for record in records] == ["a", "b", "c"]
    journal.write_json(tmp_path / "e.json", {"name": "e"})
    with pytest.raises(ParameterError, match=re.escape(str(tmp_path)) + ".*'key'"):
        journal.read_folder(tmp_path, ("name", "key"))


def test_read_records_are_sorted_by_device_then_index(tmp_path: Path) -> None:
    trials = [("drawer", 10), ("drawer", 2), ("microwave_door", 0), ("cupboard_door", 1)]
    trials += [("drawer", 0), ("cupboard_door", 0)]
    for device, index in trials:
        record = {"device": device, "index": index, "spec": {}, "result": {}}
        journal.write_json(journal.record_path(tmp_path, journal.trial_name(device, index)), record)
    records = journal.read_records(tmp_path)
    # by file name drawer-10 would come before drawer-2
    assert [(r["device"], r["index"]) for r in records] == [
        ("cupboard_door", 0),
        ("cupboard_door", 1),
        ("drawer", 0),
        ("drawer", 2),
        ("drawer", 10),
        ("microwave_door", 0),
    ]
    assert journal.read_records(tmp_path / "elsewhere") == []
    journal.write_json(journal.record_path(tmp_path, "drawer-3"), {"device": "drawer"})
    with pytest.raises(ParameterError, match="lacks the key 'index'"):
        journal.read_records(tmp_path)


def test_two_writers_of_one_record_never_collide(tmp_path: Path) -> None:
    """Two threads write the same record at once: every write succeeds, none is mixed."""
    path = tmp_path / "record.json"
    failures: list[BaseException] = []

    def write(value: int) -> None:
        for _ in range(200):
            try:
                journal.write_json(path, {"writer": value, "pad": [value] * 500})
            except Exception as error:  # the race: another writer's rename took our file
                failures.append(error)

    writers = [threading.Thread(target=write, args=(k,)) for k in range(2)]
    for writer in writers:
        writer.start()
    for writer in writers:
        writer.join()
    assert failures == []
    data = journal.read_json(path)
    assert data["pad"] == [data["writer"]] * 500
    assert files(tmp_path) == ["record.json"]


def test_series_intact_finds_a_truncated_altered_or_missing_file(tmp_path: Path) -> None:
    path = tmp_path / "drawer-0.npz"
    np.savez_compressed(path, t_s=np.arange(1000.0), f=np.sin(np.arange(1000.0)))
    whole = path.read_bytes()
    assert journal.series_intact(path)
    path.write_bytes(whole[: len(whole) - 100])  # cut short
    assert not journal.series_intact(path)
    middle = len(whole) // 2
    path.write_bytes(whole[:middle] + bytes([whole[middle] ^ 0xFF]) + whole[middle + 1 :])
    assert not journal.series_intact(path)  # one byte of the data altered: its CRC fails
    path.write_bytes(b"not a zip at all")
    assert not journal.series_intact(path)
    assert not journal.series_intact(tmp_path / "missing.npz")
