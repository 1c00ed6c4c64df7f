"""The TOML schema of a mechanism (``docs/mechanisms.md``): read a spec from a file or a dict.

Unknown or missing keys, wrong types and out-of-range values raise :class:`ParameterError` naming
the source (the file) and the key.
"""

from __future__ import annotations

import dataclasses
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


def mechanism_from_dict(data: Mapping[str, object], source: str = "mechanism") -> Mechanism:
    """A mechanism from the TOML schema of ``docs/mechanisms.md`` (parsed into a dict).

    ``type`` is ``"prismatic"`` or ``"revolute"``; the other keys are the spec's fields, the
    latch as a ``[latch]`` table. Unknown or missing keys and out-of-range values raise
    :class:`ParameterError` naming ``source`` and the key.
    """
    kind = data.get("type")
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
    for key, value in values.items():
        if isinstance(value, bool) and key not in _FLAGS:
            raise ParameterError(f"{source}: {key} must be a number, got {value!r}")
    if "latch" in data:
        table = data["latch"]
        if not isinstance(table, Mapping):
            raise ParameterError(f"{source}: latch must be a [latch] table, got {table!r}")
        latch_keys = [f.name for f in dataclasses.fields(Latch)]
        _check_keys(source, "latch.", list(table), latch_keys)
        try:
            values["latch"] = Latch(**table)
        except ParameterError as error:
            raise ParameterError(f"{source}: latch.{error}") from None
    try:
        return cls(**values)
    except ParameterError as error:
        raise ParameterError(f"{source}: {error}") from None


def load_mechanism(path: str | os.PathLike[str]) -> Mechanism:
    """Read a mechanism spec from a TOML file (schema in ``docs/mechanisms.md``)."""
    with open(path, "rb") as file:
        try:
            data = tomllib.load(file)
        except tomllib.TOMLDecodeError as error:
            raise ParameterError(f"{os.fspath(path)}: invalid TOML: {error}") from None
    return mechanism_from_dict(data, source=os.fspath(path))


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
