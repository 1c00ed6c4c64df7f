"""The time-weighted simple moving average of Sec. II-C: ``(1 / T_MA) ∫_{t−T_MA}^{t} v dτ``.

:class:`MovingAverage` is the SMA the direction estimate (:mod:`pliant.control.estimator`) and
the other direction sources (:mod:`pliant.control.strategies`) filter the hand's velocity with;
with ``compiled`` (:mod:`pliant.control.paths`) its step is the numba kernel
:func:`pliant.control.tick_kernels.sma_step` on the same state held in arrays.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from pliant.control import checks, inputs, paths
from pliant.errors import ParameterError


@dataclass(frozen=True, eq=False)
class MovingAverageParams:
    """Window of a time-weighted simple moving average (the SMA of Sec. II-C).

    Attributes:
        window_s: the window T_MA [s], > 0.
        size: number of components of the averaged signal, integer >= 1.
        nominal_dt_s: expected sample period [s], > 0; only sizes the initial buffer (the
            buffer doubles when samples come faster).
    """

    window_s: float
    size: int = 3
    nominal_dt_s: float = 1e-3

    def __post_init__(self) -> None:
        object.__setattr__(self, "window_s", checks.positive("window_s", self.window_s))
        object.__setattr__(self, "size", checks.positive_int("size", self.size))
        object.__setattr__(self, "nominal_dt_s", checks.positive("nominal_dt_s", self.nominal_dt_s))


class MovingAverage:
    """Time-weighted SMA, the discrete form of ``(1 / T_MA) ∫_{t−T_MA}^{t} v dτ`` (Sec. II-C).

    Each sample ``v_i`` holds over its period ``dt_i`` (the time since the previous sample). The
    mean is ``Σ v_i dt_i / Σ dt_i`` over the samples in the window.

    Window rule: a sample is in the window while its midpoint lies within the last ``window_s``,
    i.e. the oldest sample is evicted while ``Σ dt − dt_oldest / 2 > window_s``; the newest
    sample is always kept. With a constant ``dt`` this keeps exactly the last
    ``N = floor(window_s / dt + 1/2)`` samples (``round(window_s / dt)``; exact halves are
    ambiguous in floating point), so the mean is the plain mean of the last ``N`` samples.
    Until ``N`` samples have arrived the mean is that of the samples so far.

    Cost: O(1) per sample (amortised), from a ring buffer and running sums. The running sums
    would drift by floating-point round-off; they are recomputed exactly (``math.fsum``) from the
    buffer each time the write index wraps, which bounds the drift to one buffer's worth of
    updates and costs O(capacity) once per ``capacity`` samples.
    """

    def __init__(self, params: MovingAverageParams, compiled: bool | None = None) -> None:
        self.params = params
        self._window = params.window_s
        self._size = params.size
        self._initial_capacity = math.floor(params.window_s / params.nominal_dt_s + 0.5) + 1
        self._kernels = paths.tick_kernels() if paths.chosen(compiled) else None
        self.reset()

    @property
    def compiled(self) -> bool:
        """Whether :meth:`step` runs the kernel :func:`pliant.control.tick_kernels.sma_step`."""
        return self._kernels is not None

    def reset(self) -> None:
        """Empty the window."""
        capacity = self._initial_capacity
        if self._kernels is not None:  # the same state in arrays (tick_kernels' layout)
            self._ring = np.zeros((self._size + 1, 2 * capacity))  # rows dt, then v·dt
            self._sums_array = np.zeros(self._size + 1)  # Σ dt, Σ v·dt
            self._ints = np.array((0, 0, capacity), dtype=np.int64)  # head, count, capacity
            return
        self._dts = [0.0] * capacity  # (capacity,) ring of sample periods [s]
        self._cols = [[0.0] * capacity for _ in range(self._size)]  # size × (capacity,) v·dt
        self._sums = [0.0] * self._size  # (size,) running Σ v·dt over the window
        self._total = 0.0  # running Σ dt over the window [s]
        self._head = 0  # ring index of the oldest sample
        self._count = 0  # samples in the window

    @property
    def count(self) -> int:
        """Number of samples in the window."""
        return self._count if self._kernels is None else int(self._ints[1])

    @property
    def duration_s(self) -> float:
        """Σ dt of the samples in the window [s]."""
        return self._total if self._kernels is None else float(self._sums_array[0])

    def _grow(self) -> None:
        """Compiled path: a buffer twice the ring's capacity (the kernel filled this one)."""
        ring = np.zeros((self._size + 1, 2 * int(self._ints[2])))
        ring[:, : self._ring.shape[1]] = self._ring
        self._ring = ring

    def step(self, dt: float, value: Sequence[float] | np.ndarray) -> np.ndarray:
        """Add a sample and return the mean over the window.

        Args:
            dt: period of this sample, the time since the previous one, in [s], > 0.
            value: the sample, shape (size,), finite (not checked).

        Returns:
            The time-weighted mean over the window, shape (size,).
        """
        if not 0.0 < dt < math.inf:
            raise ParameterError(f"dt must be a finite time > 0 [s], got {dt!r}")
        size = self._size
        if isinstance(value, np.ndarray):
            values = inputs.floats("value", value, size, "")
        else:
            values = value
            if len(values) != size:
                raise ParameterError(f"value must have shape ({size},), got {len(values)} entries")
        if self._kernels is not None:
            mean = np.empty(size)
            grew = self._kernels.sma_step(
                dt,
                np.array(values, dtype=float),
                self._window,
                self._ring,
                self._sums_array,
                self._ints,
                mean,
            )
            if grew:
                self._grow()
            return mean
        dts = self._dts
        cols = self._cols
        sums = self._sums
        head = self._head
        count = self._count
        capacity = len(dts)
        total = self._total + dt
        while count and total - 0.5 * dts[head] > self._window:
            total -= dts[head]
            for k in range(size):
                sums[k] -= cols[k][head]
            head = head + 1 if head + 1 < capacity else 0
            count -= 1
        if count == 0:  # drop any round-off left in the sums
            total = dt
            sums[:] = [0.0] * size
        elif count == capacity:  # full: double the ring, oldest sample first
            self._dts = dts = dts[head:] + dts[:head] + [0.0] * capacity
            self._cols = cols = [c[head:] + c[:head] + [0.0] * capacity for c in cols]
            head = 0
            capacity *= 2
        write = head + count
        if write >= capacity:
            write -= capacity
        dts[write] = dt
        for k in range(size):
            x = values[k] * dt
            cols[k][write] = x
            sums[k] += x
        count += 1
        if write == capacity - 1:  # the write index wraps: the window is dts[head:]
            total = math.fsum(dts[head:])
            sums[:] = [math.fsum(c[head:]) for c in cols]
        self._head = head
        self._count = count
        self._total = total
        inv_total = 1.0 / total
        return np.array([s * inv_total for s in sums])
