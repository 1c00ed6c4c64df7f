"""The TOML schema of a mechanism (``docs/mechanisms.md``): read a spec from a file or a dict.

Unknown or missing keys and tables, wrong types, non-finite and out-of-range values raise
:class:`ParameterError` naming the source (the file) and the key; so does a file that is not
UTF-8 text or is larger than :data:`MAX_TOML_BYTES`, before it is parsed.
"""

from __future__ import annotations

import dataclasses
import math
import os
import tomllib
from collections.abc import Mapping
from typing import Any

import numpy as np

from pliant.errors import ParameterError
from pliant.sim.mechanisms.spec import Latch, Mechanism, Prismatic, Revolute

_TYPES: dict[str, type[Prismatic] | type[Revolute]] = {
    "prismatic": Prismatic,
    "revolute": Revolute,
}


_FLAGS = ("plinth", "pushed")  # the keys that take true or false

MAX_TOML_BYTES = 1 << 20
"""The largest mechanism file read [bytes] (1 MiB; a real one is under 2 KiB)."""


def _required(cls: type[Prismatic] | type[Revolute]) -> list[str]:
    return [
        f.name
        for f in dataclasses.fields(cls)
        if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING
    ]


def _check_keys(source: str, table: str, keys: list[str], allowed: list[str]) -> None:
    for key in keys:
        if key not in allowed:
            raise ParameterError(
                f"{source}: unknown key '{table}{key}'; allowed keys: {', '.join(allowed)}"
            )


def _check_tables(source: str, data: Mapping[str, object]) -> None:
    """Refuse a table other than ``[latch]`` (``[mechanism]`` around the keys, say) by name."""
    for key, value in data.items():
        if isinstance(value, Mapping) and key != "latch":
            raise ParameterError(
                f"{source}: unknown table '[{key}]'; the only table is [latch], the other "
                "keys go at the top of the file"
            )


def _check_finite(source: str, table: str, data: Mapping[str, object]) -> None:
    """Refuse ``inf`` and ``nan`` (TOML has both) in a number or a list of numbers."""
    for key, value in data.items():
        numbers = value if isinstance(value, list) else [value]
        if any(isinstance(x, float) and not math.isfinite(x) for x in numbers):
            raise ParameterError(f"{source}: {table}{key} must be finite, got {value!r}")


def mechanism_from_dict(data: Mapping[str, object], source: str = "mechanism") -> Mechanism:
    """A mechanism from the TOML schema of ``docs/mechanisms.md`` (parsed into a dict).

    ``type`` is ``"prismatic"`` or ``"revolute"``; the other keys are the spec's fields, the
    latch as a ``[latch]`` table. Unknown or missing keys and tables, non-finite and
    out-of-range values raise :class:`ParameterError` naming ``source`` and the key.
    """
    _check_tables(source, data)
    kind = data.get("type")
    if kind is None:
        raise ParameterError(
            f"{source}: missing required key 'type' (one of {', '.join(map(repr, _TYPES))})"
        )
    if not isinstance(kind, str) or kind not in _TYPES:
        raise ParameterError(
            f"{source}: type must be one of {', '.join(map(repr, _TYPES))}, got {kind!r}"
        )
    cls = _TYPES[kind]
    allowed = [f.name for f in dataclasses.fields(cls)]
    _check_keys(source, "", [key for key in data if key != "type"], ["type", *allowed])
    for key in _required(cls):
        if key not in data:
            raise ParameterError(f"{source}: missing required key '{key}' for type = '{kind}'")
    values = {key: value for key, value in data.items() if key not in ("type", "latch")}
    _check_finite(source, "", values)
    for key, value in values.items():
        if isinstance(value, bool) and key not in _FLAGS:
            raise ParameterError(f"{source}: {key} must be a number, got {value!r}")
    if "latch" in data:
        table = data["latch"]
        if not isinstance(table, Mapping):
            raise ParameterError(f"{source}: latch must be a [latch] table, got {table!r}")
        latch_keys = [f.name for f in dataclasses.fields(Latch)]
        _check_keys(source, "latch.", list(table), latch_keys)
        _check_finite(source, "latch.", table)
        try:
            values["latch"] = Latch(**table)
        except ParameterError as error:
            raise ParameterError(f"{source}: latch.{error}") from None
    try:
        return cls(**values)
    except ParameterError as error:
        raise ParameterError(f"{source}: {error}") from None


def load_mechanism(path: str | os.PathLike[str]) -> Mechanism:
    """Read a mechanism spec from a TOML file (schema in ``docs/mechanisms.md``).

    At most :data:`MAX_TOML_BYTES` are read: a larger file (or a device that never ends) is
    refused at once, as is a file that is not UTF-8 text.
    """
    source = os.fspath(path)
    with open(path, "rb") as file:
        raw = file.read(MAX_TOML_BYTES + 1)
    if len(raw) > MAX_TOML_BYTES:
        raise ParameterError(
            f"{source}: larger than {MAX_TOML_BYTES // 1024} KiB; a mechanism file is a few "
            "lines of TOML"
        )
    try:
        data = tomllib.loads(raw.decode("utf-8"))
    except UnicodeDecodeError as error:
        raise ParameterError(
            f"{source}: not a TOML text file (not UTF-8 at byte {error.start})"
        ) from None
    except tomllib.TOMLDecodeError as error:
        raise ParameterError(f"{source}: invalid TOML: {error}") from None
    return mechanism_from_dict(data, source=source)


def describe_mechanism(mechanism: Mechanism) -> dict[str, Any]:
    """Every field of ``mechanism`` (the latch as a table) and its type, JSON-ready values.

    Enough to rebuild it: :func:`mechanism_from_dict` accepts the result once ``latch`` is
    turned back into a :class:`Latch` and the ``None`` fields are dropped.
    """
    fields: dict[str, Any] = {"type": type(mechanism).__name__.lower()}
    for field in dataclasses.fields(mechanism):
        value = getattr(mechanism, field.name)
        if isinstance(value, Latch):
            value = dataclasses.asdict(value)
        elif isinstance(value, np.ndarray):
            value = value.tolist()
        fields[field.name] = value
    return fields
