"""Compiled (numba) kernels of the supervisor's checks of a tick: :func:`inputs_pass` and
:func:`outputs_pass`.

The reference is :meth:`pliant.control.supervisor.Supervisor.check_inputs` and
:meth:`~pliant.control.supervisor.Supervisor.check_outputs`. A kernel decides only whether a
tick passes, with the reference's tests in its order (the finiteness of the inputs' sum as
Python's ``sum`` forms it, the ranges, a repeated or jumping F/T reading, the age); a tick it
does not pass goes through the reference, for the verdict and its message, on the same state.
Cached on disk as :mod:`pliant.control.tick_kernels`; importing this module imports numba.
"""

from __future__ import annotations

import math

import numba
import numpy as np


@numba.njit(cache=True, nogil=True)
def _sum(values: np.ndarray) -> float:
    """Python's ``sum(values.tolist())``: left to right from 0."""
    total = 0.0
    for x in values:
        total += x
    return total


@numba.njit(cache=True, nogil=True)
def inputs_pass(
    dt: float,
    input_age_s: float,
    reading: np.ndarray,
    q: np.ndarray,
    qdot: np.ndarray,
    tau_ff: np.ndarray,
    limits: np.ndarray,
    last: np.ndarray,
) -> bool:
    """Whether :meth:`pliant.control.supervisor.Supervisor.check_inputs` lets the tick's inputs
    pass (True: ``last`` updated as the reference updates its state) or stops on them (False:
    nothing changed; the reference then runs, for the verdict and its message). ``limits``
    (8,): max dt, joint speed, force range, torque range, force step, torque step, max repeats,
    max input age (inf: not checked); ``last`` (8,): the previous raw reading (6), whether there
    is one (1/0), how many times in a row it came unchanged."""
    if not 0.0 < dt <= limits[0]:
        return False
    total = input_age_s + _sum(reading) + _sum(qdot) + _sum(q) + _sum(tau_ff)
    if not math.isfinite(total) or input_age_s < 0.0:
        return False
    js, fr, mr = limits[1], limits[2], limits[3]
    if not (qdot.max() <= js and qdot.min() >= -js):
        return False
    for k in range(3):
        if not (-fr <= reading[k] <= fr and -mr <= reading[k + 3] <= mr):
            return False
    repeats = last[7]
    if last[6] != 0.0:
        same = True
        for k in range(6):
            if reading[k] != last[k]:
                same = False
        if same:
            repeats += 1.0
            if repeats > limits[6]:
                return False
        else:
            repeats = 0.0
            for k in range(3):
                if not (
                    abs(reading[k] - last[k]) <= limits[4]
                    and abs(reading[k + 3] - last[k + 3]) <= limits[5]
                ):
                    return False
    if input_age_s > limits[7]:
        return False
    for k in range(6):
        last[k] = reading[k]
    last[6] = 1.0
    last[7] = repeats
    return True


@numba.njit(cache=True, nogil=True)
def outputs_pass(twist: np.ndarray, qdot_d: np.ndarray, tau: np.ndarray) -> bool:
    """Whether :meth:`pliant.control.supervisor.Supervisor.check_outputs` lets the commands
    pass: their sum, as the reference forms it, is finite."""
    return math.isfinite(_sum(twist) + _sum(qdot_d) + _sum(tau))
