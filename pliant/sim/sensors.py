"""Sensor models of the simulated robot (Sec. III-A): encoders and a six-axis F/T sensor.

The controller never sees the simulator's exact state: it reads quantised joint angles, joint
velocities differentiated from them (the paper's noisy velocity, Sec. II-C), and a wrench
reading with noise and bias. Both models are sampled once per control tick (1 kHz).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from pliant.control import checks
from pliant.control.checks import ArrayLike
from pliant.errors import ParameterError

COUNTS_PER_REV = 4096
"""Resolution of the paper's MR encoders [counts per revolution]."""

REVOLUTE_RESOLUTION_RAD = 2.0 * math.pi / COUNTS_PER_REV
"""One encoder count of a revolute joint [rad]."""


class EncoderReading(NamedTuple):
    """Quantised positions and finite-difference velocities."""

    q: np.ndarray  # (n,) quantised joint positions [rad or m]
    qdot: np.ndarray  # (n,) backward difference of q over the last tick [rad/s or m/s]


class Encoders:
    """Quantising encoders with finite-difference velocity.

    Args:
        resolution: one count of each joint, shape (n,) [rad or m].
            Revolute joints of the paper's robot: 2π/4096 rad.
    """

    def __init__(self, resolution: ArrayLike) -> None:
        self.resolution = checks.positive_vector(
            "resolution", resolution, np.atleast_1d(resolution).size
        )
        self._q_prev: np.ndarray | None = None

    def reset(self, q_true: np.ndarray) -> EncoderReading:
        """Start at ``q_true`` with zero velocity."""
        self._q_prev = self.quantise(q_true)
        return EncoderReading(self._q_prev, np.zeros_like(self._q_prev))

    def quantise(self, q_true: np.ndarray) -> np.ndarray:
        """Round to the nearest count (half to even): the reading of an ideal incremental
        encoder. A new array."""
        q = q_true / self.resolution
        np.rint(q, out=q)  # what np.round does for 0 decimals, without its wrapper
        q *= self.resolution
        return q

    def read(self, dt: float, q_true: np.ndarray) -> EncoderReading:
        """Sample the encoders one tick of ``dt`` [s] after the previous sample (new arrays)."""
        if self._q_prev is None:
            raise ParameterError("Encoders.read called before reset(q_true)")
        q = self.quantise(q_true)
        qdot = q - self._q_prev
        qdot /= dt
        self._q_prev = q
        return EncoderReading(q, qdot)


@dataclass(frozen=True, eq=False)
class ForceTorqueNoise:
    """Noise and bias of a six-axis force/torque sensor.

    Defaults resemble a JR3-class strain-gauge sensor read at 1 kHz: white noise of about
    0.1 N and 0.005 N·m (one sigma) per axis, and an unknown bias of up to a few newtons that a
    :meth:`pliant.control.wrench.WrenchConditioner.tare` removes.

    Attributes:
        force_noise_std_n: standard deviation of the force noise per axis [N], ≥ 0.
        torque_noise_std_nm: standard deviation of the moment noise per axis [N·m], ≥ 0.
        force_bias_max_n: each force axis gets a bias drawn uniformly in ± this [N], ≥ 0.
        torque_bias_max_nm: each moment axis gets a bias drawn uniformly in ± this [N·m], ≥ 0.
    """

    force_noise_std_n: float = 0.1
    torque_noise_std_nm: float = 0.005
    force_bias_max_n: float = 2.0
    torque_bias_max_nm: float = 0.1

    def __post_init__(self) -> None:
        for name in (
            "force_noise_std_n",
            "torque_noise_std_nm",
            "force_bias_max_n",
            "torque_bias_max_nm",
        ):
            object.__setattr__(self, name, checks.non_negative(name, getattr(self, name)))


NOISE_BLOCK = 1024
"""Readings whose noise :class:`ForceTorqueSensor` draws at once (one numpy call per block
instead of one per tick; the values are those of one draw per reading)."""


class ForceTorqueSensor:
    """Adds seeded noise and a constant bias to the true sensor wrench.

    The noise of reading k is ``std * standard_normal(6)``, the k-th draw after the bias from
    the sensor's own generator; it is drawn :data:`NOISE_BLOCK` readings at a time, which gives
    the same numbers (a generator's stream does not depend on how it is split into calls).

    Args:
        noise: noise and bias magnitudes.
        seed: seed of the sensor's own random generator.
    """

    def __init__(self, noise: ForceTorqueNoise, seed: int) -> None:
        self.noise = noise
        self._rng = np.random.default_rng(seed)
        self._std = np.repeat([noise.force_noise_std_n, noise.torque_noise_std_nm], 3)
        limits = np.repeat([noise.force_bias_max_n, noise.torque_bias_max_nm], 3)
        self.bias = self._rng.uniform(-limits, limits)  # (6,)
        self._noise = np.empty((0, 6))  # (NOISE_BLOCK, 6) std-scaled noise of the next readings
        self._next = 0  # row of self._noise for the next reading

    def read(self, wrench_true: np.ndarray) -> np.ndarray:
        """A noisy reading of ``wrench_true`` (6,), in the sensor's frame and convention."""
        if self._next == len(self._noise):
            self._noise = self._std * self._rng.standard_normal((NOISE_BLOCK, 6))
            self._next = 0
        noise = self._noise[self._next]
        self._next += 1
        reading = wrench_true + self.bias
        reading += noise
        return reading
