"""Shape and type checks of the inputs of one control tick (not of parameters: ``checks.py``).

The controllers' ``step`` methods run at 1 kHz. An input that is already a float64 array of the
right shape (or a float) passes with a few tests and no copy (:func:`is_array`); anything else
takes the slow path here, which converts array-likes (lists, tuples, int arrays) and raises
:class:`~pliant.errors.ParameterError` naming the argument, its expected shape and unit for
anything that is not one. Values are not checked here: a NaN or an out-of-range reading is the
supervisor's to stop on (:meth:`pliant.control.supervisor.Supervisor.check_inputs`).
"""

from __future__ import annotations

import numpy as np

from pliant.errors import ParameterError

FLOAT64 = np.dtype(np.float64)
"""The dtype of the fast path (a module constant: ``np.dtype`` per test would cost more)."""


def is_array(value: object, shape: tuple[int, ...]) -> bool:
    """Whether ``value`` is already a float64 numpy array of ``shape`` (the fast path)."""
    return type(value) is np.ndarray and value.shape == shape and value.dtype == FLOAT64


def array(name: str, value: object, shape: tuple[int, ...], unit: str) -> np.ndarray:
    """``value`` as a float array of ``shape``, or ParameterError naming ``name``.

    The slow path of a tick: for an input that is not already a float64 array of that shape
    (a list, a tuple, an int array, a wrong shape).
    """
    dims = ", ".join(str(n) for n in shape) + ("," if len(shape) == 1 else "")
    kind = "a vector" if len(shape) == 1 else "an array"
    expected = f"{name} must be {kind} of shape ({dims})" + (f" [{unit}]" if unit else "")
    try:
        converted = np.asarray(value, dtype=float)
    except (TypeError, ValueError, OverflowError):
        raise ParameterError(f"{expected}, got {type(value).__name__} {value!r}") from None
    if converted.shape != shape:
        raise ParameterError(f"{expected}, got shape {converted.shape}")
    return converted


def vector(name: str, value: object, size: int, unit: str) -> np.ndarray:
    """``value`` as a float vector of shape (size,), or ParameterError naming ``name``."""
    return array(name, value, (size,), unit)


def floats(name: str, value: object, size: int, unit: str) -> list[float]:
    """``value`` as ``size`` Python floats: a numpy array of shape (size,) (any real dtype) at
    the cost of one ``tolist()``, else through :func:`vector` (ParameterError naming
    ``name``). For the blocks that compute on Python floats."""
    if type(value) is np.ndarray and value.shape == (size,):
        return value.tolist()
    return vector(name, value, size, unit).tolist()


def scalar(name: str, value: object, unit: str) -> float:
    """``value`` as a float, or ParameterError naming ``name`` (a bool, None, a string, an
    array). The slow path of a tick, for a value not already a float (an int, a numpy
    scalar)."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ParameterError(
            f"{name} must be a number [{unit}], got {type(value).__name__} {value!r}"
        )
    return float(value)
