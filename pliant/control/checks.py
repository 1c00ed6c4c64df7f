"""Parameter checks: validate one value at construction and return it in canonical form.

Public, so that every package of pliant (and a user's own parameter classes) validates alike:
each function returns a float, an int, a bool or a read-only float64 array, and every failure
raises :class:`pliant.errors.ParameterError` (a :class:`ValueError`) whose message names the
parameter and the expected range.
"""

from __future__ import annotations

import math
import operator
from collections.abc import Sequence

import numpy as np

from pliant.errors import ParameterError

ArrayLike = float | Sequence[float] | Sequence[Sequence[float]] | np.ndarray


def frozen(array: ArrayLike, dtype: type = float) -> np.ndarray:
    """A read-only copy of ``array`` (float64 unless ``dtype`` says otherwise)."""
    array = np.array(array, dtype=dtype)  # own copy
    array.setflags(write=False)
    return array


def flag(name: str, value: object) -> bool:
    """A bool (``True`` or ``False``; no other truthy or falsy value)."""
    if not isinstance(value, bool):
        raise ParameterError(f"{name} must be a bool (true or false), got {value!r}")
    return value


def _closed_range(low: float, high: float) -> str:
    """``[low, high]`` in words, an infinite bound left out: "in [0, 1]", ">= 0", "<= 1", ""."""
    if math.isinf(low) and math.isinf(high):
        return ""
    if math.isinf(high):
        return f" >= {low}"
    if math.isinf(low):
        return f" <= {high}"
    return f" in [{low}, {high}]"


def _float(name: str, value: float) -> float:
    """``value`` as a float, or ParameterError naming ``name`` (finite or not)."""
    try:
        return float(value)
    except (TypeError, ValueError, OverflowError):
        raise ParameterError(f"{name} must be a real number, got {value!r}") from None


def real(name: str, value: float, low: float = -math.inf, high: float = math.inf) -> float:
    """A finite real number in the closed interval [low, high] (either bound may be infinite)."""
    x = _float(name, value)
    if not math.isfinite(x) or not low <= x <= high:
        raise ParameterError(
            f"{name} must be a finite number{_closed_range(low, high)}, got {value!r}"
        )
    return x


def positive(name: str, value: float, high: float = math.inf) -> float:
    """A finite real number in (0, high]."""
    interval = "> 0" if math.isinf(high) else f"in (0, {high}]"
    x = _float(name, value)
    if not math.isfinite(x):
        raise ParameterError(f"{name} must be a finite number {interval}, got {value!r}")
    if not 0.0 < x <= high:
        raise ParameterError(f"{name} must be {interval}, got {value!r}")
    return x


def non_negative(name: str, value: float, high: float = math.inf) -> float:
    """A finite real number in [0, high]."""
    return real(name, value, 0.0, high)


def positive_int(name: str, value: int) -> int:
    """An integer >= 1 (bool excluded)."""
    if isinstance(value, bool):
        raise ParameterError(f"{name} must be an integer >= 1, got {value!r}")
    try:
        n = operator.index(value)
    except TypeError:
        raise ParameterError(f"{name} must be an integer >= 1, got {value!r}") from None
    if n < 1:
        raise ParameterError(f"{name} must be an integer >= 1, got {value!r}")
    return n


def vector(name: str, value: ArrayLike, size: int) -> np.ndarray:
    """A finite float vector of shape (size,); a scalar is broadcast."""
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError, OverflowError):
        raise ParameterError(f"{name} must be a vector of {size} real numbers") from None
    if array.ndim == 0:
        array = np.full(size, float(array))
    if array.shape != (size,):
        raise ParameterError(f"{name} must have shape ({size},), got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ParameterError(f"{name} must be finite, got {array.tolist()}")
    return frozen(array)


def non_negative_vector(name: str, value: ArrayLike, size: int) -> np.ndarray:
    """A vector of shape (size,) with every entry >= 0."""
    array = vector(name, value, size)
    if np.any(array < 0.0):
        raise ParameterError(f"{name} must be >= 0 in every entry, got {array.tolist()}")
    return array


def positive_vector(name: str, value: ArrayLike, size: int) -> np.ndarray:
    """A vector of shape (size,) with every entry > 0."""
    array = vector(name, value, size)
    if np.any(array <= 0.0):
        raise ParameterError(f"{name} must be > 0 in every entry, got {array.tolist()}")
    return array


def unit_vector(name: str, value: ArrayLike, size: int = 3) -> np.ndarray:
    """A non-zero vector of shape (size,), returned normalised to unit length."""
    array = vector(name, value, size)
    norm = float(np.linalg.norm(array))
    if norm < 1e-9:
        raise ParameterError(f"{name} must be a non-zero vector, got {array.tolist()}")
    return frozen(array / norm)


def spd_matrix(
    name: str, value: ArrayLike, size: int = 3, *, allow_zero: bool = False
) -> np.ndarray:
    """A symmetric matrix of shape (size, size), positive definite (or semi-definite).

    Accepts a scalar (times identity), a vector (the diagonal) or a full matrix.
    With ``allow_zero`` the matrix may be positive semi-definite (e.g. a zero stiffness).
    """
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError, OverflowError):
        raise ParameterError(f"{name} must be a real {size}x{size} matrix") from None
    if array.ndim == 0:
        array = float(array) * np.eye(size)
    elif array.ndim == 1:
        if array.shape != (size,):
            raise ParameterError(
                f"{name} as a diagonal must have shape ({size},), got shape {array.shape}"
            )
        array = np.diag(array)
    if array.shape != (size, size):
        raise ParameterError(f"{name} must have shape ({size}, {size}), got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ParameterError(f"{name} must be finite")
    if not np.allclose(array, array.T, rtol=1e-9, atol=1e-12):
        raise ParameterError(f"{name} must be symmetric")
    smallest = float(np.linalg.eigvalsh(array).min())
    scale = max(1.0, float(np.abs(array).max()))
    if allow_zero:
        if smallest < -1e-12 * scale:
            raise ParameterError(
                f"{name} must be symmetric positive semi-definite, smallest eigenvalue {smallest}"
            )
    elif smallest <= 1e-12 * scale:
        raise ParameterError(
            f"{name} must be symmetric positive definite, smallest eigenvalue {smallest}"
        )
    return frozen(array)


def rotation_matrix(name: str, value: ArrayLike) -> np.ndarray:
    """A proper rotation matrix of shape (3, 3) (orthonormal, determinant +1)."""
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError, OverflowError):
        raise ParameterError(f"{name} must be a finite 3x3 rotation matrix") from None
    if array.shape != (3, 3) or not np.all(np.isfinite(array)):
        raise ParameterError(f"{name} must be a finite 3x3 rotation matrix")
    if not np.allclose(array @ array.T, np.eye(3), atol=1e-6) or np.linalg.det(array) < 0.0:
        raise ParameterError(f"{name} must be orthonormal with determinant +1")
    return frozen(array)
