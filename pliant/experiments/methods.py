"""The methods a trial can run, by name: where the direction comes from, and eq. (3) or not.

Each is a :class:`pliant.control` direction source plus the projection switch; the rest of the
controller (admittance gains, IK, joint PD, supervisor) is the same one parameter set for all,
so a comparison between methods compares only what differs.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from pliant.control import defaults
from pliant.control.estimator import GATED_MIN_SPEED_FRACTION, DirectionEstimatorParams
from pliant.control.model_tangent import ModelTangentDirectionParams
from pliant.control.operator import DirectionSourceParams
from pliant.control.strategies import (
    FixedDirectionParams,
    ForceAdaptiveDirectionParams,
    PathFitDirectionParams,
)
from pliant.errors import ParameterError
from pliant.experiments.params import identifier_params
from pliant.sim.grasp import GraspParams


@dataclass(frozen=True)
class Method:
    """A named method: its direction source and whether eq. (3) projects the admittance.

    Attributes:
        name: the name used on the command line and in results.
        description: one line for tables and ``--help``.
        project: eq. (3) on (True) or the plain eq. (1).
        direction: builds the direction-source parameters from (v_d [m/s], T_MA [s], d0 (3,)).
    """

    name: str
    description: str
    project: bool
    direction: Callable[[float, float, np.ndarray], DirectionSourceParams]


def _gated(v_d: float, window: float, d0: np.ndarray) -> DirectionSourceParams:
    return defaults.estimator(d0, v_d, window)


def _quick(v_d: float, window: float, d0: np.ndarray) -> DirectionSourceParams:
    return defaults.quick_estimator(d0, v_d, window)


def _fitted(v_d: float, window: float, d0: np.ndarray) -> DirectionSourceParams:
    # the identifier with the simulated grasp's compliance, as beside every trial
    return ModelTangentDirectionParams(
        defaults.estimator(d0, v_d, window), identifier_params(GraspParams())
    )


def _plain_sma(v_d: float, window: float, d0: np.ndarray) -> DirectionSourceParams:
    return DirectionEstimatorParams.paper(window, d0)


def _fixed(v_d: float, window: float, d0: np.ndarray) -> DirectionSourceParams:
    return FixedDirectionParams(window, d0)


def _path_fit(v_d: float, window: float, d0: np.ndarray) -> DirectionSourceParams:
    return PathFitDirectionParams(window, d0)


def _force_adaptive(v_d: float, window: float, d0: np.ndarray) -> DirectionSourceParams:
    return ForceAdaptiveDirectionParams(window, d0, min_speed_m_s=GATED_MIN_SPEED_FRACTION * v_d)


METHODS: dict[str, Method] = {
    m.name: m
    for m in (
        Method(
            "gated",
            "ours: the paper's method, gated estimator (displacement, speed, turn), stall probe",
            True,
            _gated,
        ),
        Method(
            "quick",
            "ours: gated, and a window of coherent motion doing work is trusted at once",
            True,
            _quick,
        ),
        Method(
            "fitted",
            "ours: gated, then the tangent of the identified circle or line once it is sure",
            True,
            _fitted,
        ),
        Method(
            "paper", "the paper's method: plain SMA estimate, projection eq. (3)", True, _plain_sma
        ),
        Method(
            "no_projection", "plain SMA estimate, no projection: eq. (1) only", False, _plain_sma
        ),
        Method(
            "fixed",
            "baseline: pure admittance towards the constant direction d0, no projection",
            False,
            _fixed,
        ),
        Method(
            "epc",
            "baseline after Jain & Kemp: tangent of a circle/line fitted to the hand's path",
            False,
            _path_fit,
        ),
        Method(
            "adaptive",
            "baseline after Karayiannidis et al.: tangent turned by the force across it, eq. (3)",
            True,
            _force_adaptive,
        ),
    )
}


def method(name: str) -> Method:
    """The method called ``name``; ParameterError listing the known ones otherwise."""
    try:
        return METHODS[name]
    except KeyError:
        raise ParameterError(f"method must be one of {', '.join(METHODS)}, got {name!r}") from None
