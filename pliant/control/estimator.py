"""Estimate of the path of least resistance: the motion direction ``d`` (Sec. II-C, III-B).

The paper filters the measured hand velocity ``ṗ_m`` with a simple moving average (SMA) over a
window ``T_MA`` and normalises it (Sec. II-C),

    ṗ_filt(t) = (1 / T_MA) ∫_{t−T_MA}^{t} ṗ_m(τ) dτ,        d_filt = ṗ_filt / |ṗ_filt|,

with a deadzone on ``ṗ_m`` so that ``d_filt`` stays well defined at very small velocities
(Sec. III-B). ``d_filt`` replaces ``d`` in eq. (3) and sets the attractor velocity
``ṗ_d = v_d d`` (Sec. II-B, step 3).

:class:`DirectionEstimator` implements this and adds two optional gates (on by default, off in
:meth:`DirectionEstimatorParams.paper`): before a latch breaks away, the stuck mechanism pushes
the hand back and forth, and a plain SMA of that jitter can flip or swing perpendicular to the
true path. The **displacement gate** holds ``d0`` until the hand has really moved
(``min_displacement_m`` of net displacement since reset); the **reversal gate** rejects an
estimate that turns more than ``max_turn_rad`` away from the held direction in one step; the
**retreat gate** rejects an estimate that points back towards where the hand started (a negative
component along the net displacement since reset). A one-DoF mechanism driven open moves away
from its closed pose: on a circle the tangent makes half the swept angle with the chord, so it
keeps a positive component along it up to a half-turn, far beyond any goal here. A hand that
moves back is being dragged by the mechanism (a lid's weight, a closing spring) while the robot
cannot follow, and a plain SMA would follow it round and drive the mechanism shut. An optional
**turn-rate limit** lets a trusted estimate turn by at most ``max_turn_rate_rad_s · dt`` per step
(towards the new estimate, on the great circle): a handle's path turns slowly (``v_d / r``), but
when eq. (3) drops the stiffness across a new estimate the force that a held latch had built
across it pushes the hand sideways for a moment, and an unlimited SMA follows that release. The
output is always a unit vector: the new estimate, the held one exactly, or one turned towards
the new estimate from the held one.

An optional **coherence rule** (the ``quick`` preset, :meth:`DirectionEstimatorParams.quick`)
lets the estimate trust the motion before the displacement gate opens, as soon as the recent
motion says that the mechanism moves. With ``ṡ`` the measured velocity smoothed by a
first-order low-pass of time constant ``τ_c`` (the encoders' count noise removed, the motion
kept), the **coherence** of the rule's window ``T_c = min(T_MA, coherent_min_time_s)``

    c(t) = |∫_{t−T_c}^{t} ṡ dτ| / ∫_{t−T_c}^{t} |ṡ| dτ  ∈ [0, 1]

is 1 for a straight motion and at most 1/2 for any back-and-forth whose period fits in the
window (a closed loop is at least twice as long as its diameter). The window is the rule's own,
not the SMA's: a long ``T_MA`` would keep the grasp's jerk at the start in view for as long and
dilute a motion that starts late, while what the rule asks is whether the hand moves now. The
rule holds once ``T_c`` has passed since reset, when ``c >= min_coherence``, the window's mean
speed ``|∫ ṗ_m dτ| / T_c >= coherent_min_speed_m_s``, the hand did positive work on the
mechanism over the window, ``−∫ f · ṗ_m dτ > 0`` (``f`` the contact force on the hand: a hand
that the mechanism pushes back, the elastic give of a grasp or a held latch letting go, a lid's
weight, is not opening it), and the window's mean velocity is within
``coherent_max_angle_rad`` of the SMA's ``ṗ_filt`` (a short window can hold only the return of
the grasp's jerk at the start, straight and coherent, while the SMA holds it out and back and
sees the mechanism's motion). While the rule holds and the displacement gate does not, the
estimate is the normalised mean velocity over the rule's window (the SMA may still hold the
jerk); once the gate is open it is the SMA's ``ṗ_filt``, as without the rule. Once the push
along the held direction has reached ``coherent_max_push_n`` the rule is off until reset: the
mechanism is held by a catch, whose first motion mixes the hand's elastic release with the
path, and the estimate waits for the displacement gate as without the rule. The reversal,
retreat and turn-rate gates apply as before.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import NamedTuple, Protocol

import numpy as np

from pliant.control import checks, inputs, paths
from pliant.control.checks import ArrayLike
from pliant.control.sma import MovingAverage, MovingAverageParams
from pliant.errors import ParameterError

_NO_FORCE = np.zeros(3)  # the compiled step's force when the caller gives none
_NO_FORCE.setflags(write=False)

# The bits of tick_kernels.estimator_step's result (there as UPDATED, GREW, TRUSTED,
# JUDGED_GREW; here without importing numba).
_UPDATED, _GREW, _TRUSTED, _JUDGED_GREW = 1, 2, 4, 8

#: Speed below which the paper variant cannot normalise ``ṗ_filt`` and holds ``d`` [m/s]: far
#: below any real motion, it only guards the division of Sec. II-C against an exact zero.
PAPER_MIN_SPEED_M_S = 1e-9


def check_source_fields(params: object) -> None:
    """Validate, in place, the fields every direction source's (frozen) parameters have.

    ``window_s`` > 0 [s] (the SMA reported as ``v_filtered``), ``d0`` non-zero (stored as a
    read-only unit vector), ``nominal_dt_s`` > 0 [s]; ParameterError naming the field otherwise.
    """
    set_ = object.__setattr__
    set_(params, "window_s", checks.positive("window_s", params.window_s))
    set_(params, "d0", checks.unit_vector("d0", params.d0))
    set_(params, "nominal_dt_s", checks.positive("nominal_dt_s", params.nominal_dt_s))


def initial_direction(params_d0: np.ndarray, d0: ArrayLike | None) -> np.ndarray:
    """The direction a source holds after ``reset(d0)``: ``d0`` as a read-only unit vector
    (ParameterError naming it if it is not a non-zero (3,) vector), or ``params_d0`` (already
    one) when None."""
    return params_d0 if d0 is None else checks.unit_vector("d0", d0)


GATED_MIN_SPEED_FRACTION = 0.4
"""The ``gated`` estimator (:meth:`DirectionEstimatorParams.gated`) trusts a filtered speed
above this fraction of v_d: slower motion is stall, jitter or encoder noise, not the
mechanism's path."""

GATED_MIN_DISPLACEMENT_M = 0.01
"""Net hand displacement before the ``gated`` estimator trusts the measurement [m]: above the
~5 mm a compliant hand gives against a stuck 20 N latch, plus encoder noise."""

QUICK_MIN_SPEED_FRACTION = 0.2
"""The ``quick`` estimator's coherence rule (:meth:`DirectionEstimatorParams.quick`) trusts a
filtered speed above this fraction of v_d (docs/controller.md §2)."""

QUICK_MIN_COHERENCE = 0.8
"""Coherence of the window's smoothed motion from which the ``quick`` estimator trusts it:
above the 1/2 that bounds any back-and-forth within the window (docs/controller.md §2)."""

QUICK_MAX_PUSH_N = 40.0
"""Push along the held direction [N] from which the ``quick`` estimator's coherence rule is off
for the run: the stall probe's start force (:class:`~pliant.control.probe.StallProbeParams`),
so that the rule never takes over from the probe's sweep (docs/controller.md §2)."""

QUICK_MIN_TIME_S = 0.3
"""Time since reset before the ``quick`` estimator's coherence rule judges the window [s] (the
window's own length when shorter): the paper's shortest T_MA, longer than the grasp's jerk when
the controller starts (docs/controller.md §2)."""

QUICK_MAX_ANGLE_RAD = math.acos(QUICK_MIN_COHERENCE)
"""Largest angle between the ``quick`` rule's window and the SMA for the rule to hold [rad]
(36.9°, the angle whose cosine is the rule's coherence): when the mechanism moves both windows
see that motion, while the end of the grasp's jerk at the start, coherent in the rule's short
window, is cancelled by its start in the SMA's longer one (docs/controller.md §2)."""

QUICK_COHERENCE_TIME_S = 0.02
"""Time constant τ_c of the low-pass the coherence smooths the hand's velocity with [s]
(docs/controller.md §2)."""

GATED_MAX_TURN_RATE_RAD_S = 1.0
"""The fastest the ``gated`` estimate turns once trusted [rad/s]: five times the fastest turn
of a handle's path in the suites (v_d = 0.05 m/s on a 0.25 m radius: 0.2 rad/s), yet slow
enough that the hand's sideways give when eq. (3) drops the stiffness across a new estimate
(tenths of a second) cannot swing it (docs/controller.md §2)."""


@dataclass(frozen=True, eq=False)
class DirectionEstimatorParams:
    """Parameters of the motion-direction estimate (Sec. II-C, III-B).

    Four presets: :meth:`gated` (the ``gated`` method of the benchmarks and the documented
    default: speed gate 0.4·v_d, 10 mm displacement gate, 1 rad/s turn limit), :meth:`quick`
    (``gated`` with the coherence rule: coherence 0.8 at 0.2·v_d), :meth:`paper` (the plain
    estimator of the paper) and :meth:`robust` (the field defaults below, which do not depend
    on v_d). They are chosen for commanded speeds ``v_d`` in [0.01, 0.05] m/s
    (Sec. III-C).

    Attributes:
        window_s: the SMA window T_MA [s], > 0 (the paper uses 0.3 to 1.0 s; longer is smoother
            but lags more, Sec. III-C).
        d0: initial direction d0 (Sec. II-B, step 1), shape (3,), non-zero; stored normalised.
            Only its hemisphere needs to be right.
        deadzone_m_s: a measured velocity with norm below this enters the SMA as zero
            (Sec. III-B) [m/s], >= 0. Default 2 mm/s, a fifth of the slowest ``v_d``: real
            motion at the commanded speed passes untouched, standstill noise is removed.
        min_speed_m_s: filtered speed ``|ṗ_filt|`` below which ``d`` is not updated and the
            previous direction is held [m/s], > 0. Default 2 mm/s: below a fifth of the slowest
            ``v_d`` the hand is essentially stalled and the direction of ``ṗ_filt`` is noise.
        min_displacement_m: net displacement ``|∫ ṗ_m dt|`` since reset that must be reached
            before an estimate is used; until then d0 is held [m], >= 0 (0 disables).
            Default 5 mm: above the few-millimetre back-and-forth excursion expected of a
            compliant hand pushing a stuck latch (an assumption to check against the
            admittance in use), yet only half a second of motion at the slowest ``v_d``. Once
            reached the gate stays open until reset.
        reject_reversal: reject (and hold the previous direction) an estimate ``u`` with
            ``u · d_held < cos(max_turn_rad)`` (with a 1e-12 round-off margin, so an estimate
            exactly ``max_turn_rad`` away passes).
        max_turn_rad: the largest accepted angle between an estimate and the held direction
            [rad], in (0, π] (π disables the gate). Default π/2: the opposite hemisphere is
            rejected, which also rejects a first estimate outside d0's hemisphere (the paper
            requires d0 in the right hemisphere, Sec. II-B). The gate acts per step: the SMA
            turns a real direction by far less than this per step, even on a tight door arc, so
            a gradual turn is always followed; only an abrupt flip is rejected.
        reject_retreat: reject (and hold the previous direction) an estimate ``u`` with
            ``u · Δp < 0``, ``Δp`` the net displacement since reset (module docstring): the
            hand moving back towards where it started is the mechanism dragging it, not the
            way open. Acts once the displacement gate is open (``Δp`` of at least
            ``min_displacement_m``; with 0 the first estimates pass while ``Δp`` is too small
            to judge).
        max_turn_rate_rad_s: the fastest a trusted estimate may turn [rad/s], > 0 (``inf``, the
            default: no limit). The first estimate that replaces d0 is not limited.
        min_coherence: the coherence rule (module docstring): the window's coherence ``c``
            from which an estimate is taken although the displacement or speed gate holds, in
            [0, 1]; 0 (the default) disables the rule.
        coherent_min_speed_m_s: the mean speed ``|∫ ṗ_m dτ| / T_c`` over the rule's window
            that the coherence rule needs [m/s], > 0.
        coherent_max_push_n: the push ``−f · d`` along the held direction [N], > 0, from
            which the coherence rule is off until reset (``inf``: never).
        coherent_max_angle_rad: the largest angle between the mean velocity over the rule's
            window and the SMA's ``ṗ_filt`` for the rule to hold [rad], in (0, π] (π, the
            default: no check).
        coherent_min_time_s: the length ``T_c`` of the window the coherence rule judges, and
            the time since reset before it judges [s], > 0; ``window_s`` when that is shorter.
        coherence_time_s: time constant τ_c of the low-pass ``ṡ`` that ``c`` is computed from
            [s], > 0.
        nominal_dt_s: expected control period [s], > 0; sizes the SMA buffer only.
    """

    window_s: float
    d0: ArrayLike
    deadzone_m_s: float = 0.002
    min_speed_m_s: float = 0.002
    min_displacement_m: float = 0.005
    reject_reversal: bool = True
    max_turn_rad: float = math.pi / 2
    reject_retreat: bool = True
    max_turn_rate_rad_s: float = math.inf
    min_coherence: float = 0.0
    coherent_min_speed_m_s: float = 0.002
    coherent_max_push_n: float = math.inf
    coherent_max_angle_rad: float = math.pi
    coherent_min_time_s: float = QUICK_MIN_TIME_S
    coherence_time_s: float = QUICK_COHERENCE_TIME_S
    nominal_dt_s: float = 1e-3
    cos_max_turn: float = field(init=False, repr=False)

    def __post_init__(self) -> None:
        check_source_fields(self)
        set_ = object.__setattr__
        set_(self, "deadzone_m_s", checks.non_negative("deadzone_m_s", self.deadzone_m_s))
        set_(self, "min_speed_m_s", checks.positive("min_speed_m_s", self.min_speed_m_s))
        set_(
            self,
            "min_displacement_m",
            checks.non_negative("min_displacement_m", self.min_displacement_m),
        )
        checks.flag("reject_reversal", self.reject_reversal)
        checks.flag("reject_retreat", self.reject_retreat)
        rate = self.max_turn_rate_rad_s
        if not (isinstance(rate, (int, float)) and rate == math.inf):  # inf: no limit
            set_(self, "max_turn_rate_rad_s", checks.positive("max_turn_rate_rad_s", rate))
        set_(self, "max_turn_rad", checks.positive("max_turn_rad", self.max_turn_rad, math.pi))
        set_(self, "cos_max_turn", math.cos(self.max_turn_rad))
        set_(self, "min_coherence", checks.non_negative("min_coherence", self.min_coherence, 1.0))
        for name in ("coherent_min_speed_m_s", "coherent_min_time_s", "coherence_time_s"):
            set_(self, name, checks.positive(name, getattr(self, name)))
        push = self.coherent_max_push_n
        if not (isinstance(push, (int, float)) and push == math.inf):  # inf: never off
            set_(self, "coherent_max_push_n", checks.positive("coherent_max_push_n", push))
        angle = checks.positive("coherent_max_angle_rad", self.coherent_max_angle_rad, math.pi)
        set_(self, "coherent_max_angle_rad", angle)

    @classmethod
    def gated(
        cls, window_s: float, d0: ArrayLike, v_d_m_s: float, nominal_dt_s: float = 1e-3
    ) -> DirectionEstimatorParams:
        """The ``gated`` estimator for an attractor speed ``v_d_m_s`` [m/s], > 0: speed gate
        :data:`GATED_MIN_SPEED_FRACTION` · v_d, displacement gate
        :data:`GATED_MIN_DISPLACEMENT_M`, turn rate :data:`GATED_MAX_TURN_RATE_RAD_S`, reversal
        and retreat gates on (docs/controller.md §2)."""
        v_d = checks.positive("v_d_m_s", v_d_m_s)
        return cls(
            window_s,
            d0,
            min_speed_m_s=GATED_MIN_SPEED_FRACTION * v_d,
            min_displacement_m=GATED_MIN_DISPLACEMENT_M,
            max_turn_rate_rad_s=GATED_MAX_TURN_RATE_RAD_S,
            nominal_dt_s=nominal_dt_s,
        )

    @classmethod
    def quick(
        cls, window_s: float, d0: ArrayLike, v_d_m_s: float, nominal_dt_s: float = 1e-3
    ) -> DirectionEstimatorParams:
        """The ``quick`` estimator for an attractor speed ``v_d_m_s`` [m/s], > 0: the gates of
        :meth:`gated` and the coherence rule, coherence :data:`QUICK_MIN_COHERENCE` at
        :data:`QUICK_MIN_SPEED_FRACTION` · v_d after :data:`QUICK_MIN_TIME_S`, τ_c
        :data:`QUICK_COHERENCE_TIME_S`, off from a push of :data:`QUICK_MAX_PUSH_N`, its
        window and the SMA within :data:`QUICK_MAX_ANGLE_RAD` (docs/controller.md §2)."""
        return replace(
            cls.gated(window_s, d0, v_d_m_s, nominal_dt_s),
            min_coherence=QUICK_MIN_COHERENCE,
            coherent_min_speed_m_s=QUICK_MIN_SPEED_FRACTION * v_d_m_s,
            coherent_max_push_n=QUICK_MAX_PUSH_N,
            coherent_max_angle_rad=QUICK_MAX_ANGLE_RAD,
            coherent_min_time_s=QUICK_MIN_TIME_S,
            coherence_time_s=QUICK_COHERENCE_TIME_S,
        )

    @classmethod
    def paper(
        cls,
        window_s: float,
        d0: ArrayLike,
        deadzone_m_s: float = 0.002,
        nominal_dt_s: float = 1e-3,
    ) -> DirectionEstimatorParams:
        """The estimator of the paper: SMA, deadzone and normalisation only (Sec. II-C, III-B).

        No displacement, reversal or retreat gate; ``d`` is updated whenever ``ṗ_filt`` is
        non-zero (above :data:`PAPER_MIN_SPEED_M_S`).
        """
        return cls(
            window_s,
            d0,
            deadzone_m_s=deadzone_m_s,
            min_speed_m_s=PAPER_MIN_SPEED_M_S,
            min_displacement_m=0.0,
            reject_reversal=False,
            reject_retreat=False,
            nominal_dt_s=nominal_dt_s,
        )

    @classmethod
    def robust(cls, window_s: float, d0: ArrayLike) -> DirectionEstimatorParams:
        """The field defaults: gates at 2 mm/s and 5 mm whatever v_d, no turn-rate limit
        (not the ``gated`` method's values: :meth:`gated`)."""
        return cls(window_s, d0)

    def build(self) -> DirectionEstimator:
        """The estimator these parameters describe (see :class:`DirectionSource`)."""
        return DirectionEstimator(self)


class DirectionSource(Protocol):
    """Where the operator's motion direction ``d`` comes from: the paper's estimator
    (:class:`DirectionEstimator`) or an alternative strategy. Built by ``params.build()``."""

    def reset(self, d0: ArrayLike | None = None) -> None:
        """Back to the initial direction, history emptied.

        Args:
            d0: the initial direction of this run, shape (3,), non-zero (normalised;
                :func:`initial_direction`), or None for the parameters' ``d0``.
        """
        ...

    def step(
        self,
        dt: float,
        v_world_hand: np.ndarray,
        p_world_hand: np.ndarray | None = None,
        f_world: np.ndarray | None = None,
    ) -> DirectionEstimate:
        """One tick: measured hand velocity (3,) [m/s], position (3,) [m] and contact force
        (3,) [N], world frame → the unit direction and diagnostics."""
        ...


class DirectionEstimate(NamedTuple):
    """One step of the direction estimate (world frame)."""

    direction: np.ndarray  # (3,) unit motion direction d (new estimate or the held one)
    v_filtered: np.ndarray  # (3,) SMA ṗ_filt of the deadzoned measured velocity [m/s]
    trusted: bool  # True once d comes from the measurement rather than d0


class DirectionEstimator:
    """Measured hand velocity → unit motion direction ``d`` (Sec. II-C, III-B, module docs).

    Per step: the measured velocity ``ṗ_m`` is integrated into the net displacement; set to
    zero if ``|ṗ_m| < deadzone_m_s``; averaged by the SMA into ``ṗ_filt`` (with the coherence
    rule the same window also averages the low-passed ``ṡ``, ``|ṡ|`` and ``f · ṗ_m``). If the
    displacement gate is open and ``|ṗ_filt| >= min_speed_m_s``, or the coherence rule holds,
    ``u = ṗ_filt / |ṗ_filt|`` becomes the new direction unless the reversal or the retreat gate
    rejects it; otherwise the held direction is returned (the same array object). Inputs must
    be finite: the supervisor screens them upstream.

    State: the SMA window, the net displacement, the held direction and whether it is trusted;
    with the coherence rule the low-pass ``ṡ``, the time since reset, the last coherence and
    whether the push has turned the rule off.
    """

    def __init__(self, params: DirectionEstimatorParams, compiled: bool | None = None) -> None:
        self.params = params
        compiled = paths.chosen(compiled)
        self._coherence_rule = params.min_coherence > 0.0
        self._sma = MovingAverage(
            MovingAverageParams(params.window_s, nominal_dt_s=params.nominal_dt_s), compiled
        )
        self._coherent_speed_sq = params.coherent_min_speed_m_s**2
        self._judged_after_s = min(params.window_s, params.coherent_min_time_s)
        # the coherence rule's window T_c: ṗ_m (3), ṡ (3), |ṡ| and f · ṗ_m (None without it)
        self._judged = (
            MovingAverage(
                MovingAverageParams(self._judged_after_s, size=8, nominal_dt_s=params.nominal_dt_s),
                compiled,
            )
            if self._coherence_rule
            else None
        )
        self._inv_tau = 1.0 / params.coherence_time_s
        # the cosine the rule's window and the SMA must reach; -1 (π): no check
        self._cos_max_angle = math.cos(params.coherent_max_angle_rad)
        self._kernels = self._sma._kernels
        self._deadzone_sq = params.deadzone_m_s**2
        self._min_speed_sq = params.min_speed_m_s**2
        self._min_disp_sq = params.min_displacement_m**2
        self._reject = params.reject_reversal
        self._reject_retreat = params.reject_retreat
        self._turn_rate = params.max_turn_rate_rad_s
        # Round-off margin: an estimate exactly max_turn_rad away (e.g. perpendicular) passes.
        self._min_dot = params.cos_max_turn - 1e-12
        # The compiled path's constants (tick_kernels.estimator_step's layout)
        self._constants = np.array(
            (
                params.window_s,
                self._deadzone_sq,
                self._min_speed_sq,
                self._min_disp_sq,
                float(self._reject),
                float(self._reject_retreat),
                self._turn_rate,
                self._min_dot,
                params.min_coherence,
                self._coherent_speed_sq,
                self._inv_tau,
                params.coherent_max_push_n,
                self._judged_after_s,
                self._cos_max_angle,
            )
        )
        self.reset()

    @property
    def compiled(self) -> bool:
        """Whether :meth:`step` runs the kernel :func:`pliant.control.tick_kernels.
        estimator_step`."""
        return self._kernels is not None

    def reset(self, d0: ArrayLike | None = None) -> None:
        """Empty the SMA, zero the displacement and hold ``d0`` (default ``params.d0``).

        Args:
            d0: new initial direction, shape (3,), non-zero (normalised), or None.
        """
        direction = initial_direction(self.params.d0, d0)
        self._direction = direction  # (3,) held direction, read-only
        self._held = tuple(direction.tolist())
        self._trusted = False
        self._gate_open = self._min_disp_sq == 0.0
        self._disp = [0.0, 0.0, 0.0]  # (3,) ∫ ṗ_m dt since reset [m]
        self._smooth = [0.0, 0.0, 0.0]  # (3,) the coherence rule's low-pass ṡ [m/s]
        self._elapsed = 0.0  # time since reset [s]
        self._judged_velocity = (0.0, 0.0, 0.0)  # (3,) mean ṗ_m over the rule's window [m/s]
        self._coherence = 0.0  # the window's coherence after the last step
        self._pushed = False  # the push reached coherent_max_push_n: the rule is off
        self._sma.reset()
        if self._judged is not None:
            self._judged.reset()
        if self._kernels is not None:  # tick_kernels.estimator_step's layout
            self._state = np.zeros(30)
            self._state[3:6] = direction
            self._state[7] = float(self._gate_open)

    @property
    def coherence(self) -> float:
        """The coherence ``c`` of the window after the last step (module docstring), in [0, 1];
        0 without the coherence rule and until the smoothed velocity is non-zero."""
        if self._kernels is not None:
            return float(self._state[28])
        return self._coherence

    @property
    def judged_velocity_m_s(self) -> np.ndarray:
        """Mean measured velocity over the coherence rule's window ``T_c`` after the last step,
        world frame, shape (3,) [m/s] (module docstring): the estimate the rule takes when it
        holds and the displacement gate does not; zeros without the rule."""
        if self._kernels is not None:
            if not self._coherence_rule:
                return np.zeros(3)
            return self._state[19:22].copy()
        return np.array(self._judged_velocity)

    @property
    def displacement_m(self) -> np.ndarray:
        """Net displacement ``∫ ṗ_m dt`` since reset, world frame, shape (3,) [m]."""
        if self._kernels is not None:
            return self._state[:3].copy()
        return np.array(self._disp)

    def step(
        self,
        dt: float,
        v_world_hand: np.ndarray,
        p_world_hand: np.ndarray | None = None,
        f_world: np.ndarray | None = None,
    ) -> DirectionEstimate:
        """Update the estimate with one velocity measurement.

        Args:
            dt: time since the previous measurement in [s], > 0.
            v_world_hand: measured linear velocity ``ṗ_m`` of the hand, world frame, shape (3,)
                [m/s], finite (not checked: the supervisor screens it); a list or tuple is taken
                as a vector, another shape raises ParameterError.
            p_world_hand: hand position (3,) [m]; unused (the SMA needs only the velocity),
                accepted so that every :class:`DirectionSource` is called alike.
            f_world: contact force the environment exerts on the hand (3,) [N], finite; the
                coherence rule's work (None: no work, so the rule never holds); unused without
                the rule.

        Returns:
            The direction (unit, shape (3,)), ``ṗ_filt`` and whether the direction is trusted.
        """
        if not 0.0 < dt < math.inf:
            raise ParameterError(f"dt must be a finite time > 0 [s], got {dt!r}")
        if type(v_world_hand) is not np.ndarray or v_world_hand.shape != (3,):  # the slow path
            v_world_hand = inputs.vector("v_world_hand", v_world_hand, 3, "m/s")
        if self._kernels is not None:
            return self._compiled_step(dt, v_world_hand, f_world)
        vx, vy, vz = v_world_hand.tolist()
        disp = self._disp
        disp[0] += vx * dt
        disp[1] += vy * dt
        disp[2] += vz * dt
        if not self._gate_open:
            self._gate_open = (
                disp[0] * disp[0] + disp[1] * disp[1] + disp[2] * disp[2] >= self._min_disp_sq
            )
        if vx * vx + vy * vy + vz * vz < self._deadzone_sq:  # Sec. III-B deadzone
            sample = (0.0, 0.0, 0.0)
        else:
            sample = (vx, vy, vz)
        if self._coherence_rule:
            v_filtered, coherent = self._coherent_step(dt, sample, f_world)
        else:
            v_filtered = self._sma.step(dt, sample)
            coherent = False
        if self._gate_open or coherent:
            fx, fy, fz = v_filtered.tolist()
            speed_sq = fx * fx + fy * fy + fz * fz
            if not (self._gate_open and speed_sq >= self._min_speed_sq) and coherent:
                fx, fy, fz = self._judged_velocity  # what the rule judged, not the longer SMA
                speed_sq = fx * fx + fy * fy + fz * fz
            if coherent or speed_sq >= self._min_speed_sq:
                inv = 1.0 / math.sqrt(speed_sq)
                ux, uy, uz = fx * inv, fy * inv, fz * inv  # d_filt of Sec. II-C
                hx, hy, hz = self._held
                turn_ok = not self._reject or ux * hx + uy * hy + uz * hz >= self._min_dot
                retreat = self._reject_retreat and ux * disp[0] + uy * disp[1] + uz * disp[2] < 0.0
                if turn_ok and not retreat:
                    if self._trusted and self._turn_rate < math.inf:
                        ux, uy, uz = _turned_towards(self._held, (ux, uy, uz), self._turn_rate * dt)
                    direction = np.array((ux, uy, uz))
                    direction.setflags(write=False)
                    self._direction = direction
                    self._held = (ux, uy, uz)
                    self._trusted = True
        return DirectionEstimate(self._direction, v_filtered, self._trusted)

    def _coherent_step(
        self, dt: float, sample: tuple[float, float, float], f_world: np.ndarray | None
    ) -> tuple[np.ndarray, bool]:
        """The SMA's step with the coherence rule: the deadzoned velocity ``sample`` (3,)
        [m/s] into the SMA (→ ṗ_filt (3,) [m/s]) and into the low-pass ``ṡ`` (gain
        ``1 − exp(−dt / τ_c)``), the rule's window of (sample, ṡ, |ṡ|, f · sample); ṗ_filt and
        whether the rule holds."""
        self._elapsed += dt
        a = -math.expm1(-dt * self._inv_tau)
        s = self._smooth
        s[0] += a * (sample[0] - s[0])
        s[1] += a * (sample[1] - s[1])
        s[2] += a * (sample[2] - s[2])
        sx, sy, sz = s
        px, py, pz = sample
        if f_world is None:
            power = 0.0
        else:
            gx, gy, gz = f_world.tolist()
            power = gx * px + gy * py + gz * pz  # the environment's power on the hand [W]
            hx, hy, hz = self._held
            if -(gx * hx + gy * hy + gz * hz) >= self.params.coherent_max_push_n:
                self._pushed = True
        v_filtered = self._sma.step(dt, sample)
        judged = self._judged.step(
            dt, (px, py, pz, sx, sy, sz, math.sqrt(sx * sx + sy * sy + sz * sz), power)
        )
        vx, vy, vz, mx, my, mz, path, work = judged.tolist()
        self._judged_velocity = (vx, vy, vz)
        net = math.sqrt(mx * mx + my * my + mz * mz)
        # |Σ ṡ dt| <= Σ |ṡ| dt; min() only clips the round-off of the two sums
        self._coherence = min(1.0, net / path) if path > 0.0 else 0.0
        coherent = (
            not self._pushed
            and self._elapsed >= self._judged_after_s
            and path > 0.0
            and net >= self.params.min_coherence * path
            and vx * vx + vy * vy + vz * vz >= self._coherent_speed_sq
            and work < 0.0  # the hand's work on the mechanism is −Σ f · ṗ_m dt > 0
        )
        if coherent and self._cos_max_angle > -1.0:  # the SMA sees the same motion
            ax, ay, az = v_filtered.tolist()
            dot = ax * vx + ay * vy + az * vz
            norms = math.sqrt((ax * ax + ay * ay + az * az) * (vx * vx + vy * vy + vz * vz))
            coherent = dot > 0.0 and dot >= self._cos_max_angle * norms
        return v_filtered, coherent

    def _compiled_step(
        self, dt: float, v_world_hand: np.ndarray, f_world: np.ndarray | None
    ) -> DirectionEstimate:
        """:meth:`step` through :func:`pliant.control.tick_kernels.estimator_step` (float64
        (3,) velocity and force, None: zero)."""
        v_filtered = np.empty(3)
        f = _NO_FORCE if f_world is None else f_world
        status = self._kernels.estimator_step(
            dt, v_world_hand, f, *self._kernel_state(), v_filtered
        )
        direction, trusted = self._kernel_result(status)
        return DirectionEstimate(direction, v_filtered, trusted)

    def _kernel_state(self) -> tuple[np.ndarray, ...]:
        """The arrays of :func:`pliant.control.tick_kernels.estimator_step` (compiled path):
        constants, the SMA's ring, sums and counters, those of the coherence rule's window
        (without the rule the SMA's stand in, unread), the state; the kernel, alone or in the
        operator's, updates them in place."""
        sma = self._sma
        judged = sma if self._judged is None else self._judged
        return (
            self._constants,
            sma._ring,
            sma._sums_array,
            sma._ints,
            judged._ring,
            judged._sums_array,
            judged._ints,
            self._state,
        )

    def _kernel_result(self, status: int) -> tuple[np.ndarray, bool]:
        """After the kernel returned ``status`` (its bits): the direction (the held array, or
        a new read-only one) and whether it is trusted; the SMA's buffer grown if it filled."""
        if status & _UPDATED:
            direction = self._state[3:6].copy()
            direction.setflags(write=False)
            self._direction = direction
        if status & _GREW:
            self._sma._grow()
        if status & _JUDGED_GREW:
            self._judged._grow()
        return self._direction, status & _TRUSTED != 0


def _turned_towards(
    held: tuple[float, float, float], new: tuple[float, float, float], max_angle_rad: float
) -> tuple[float, float, float]:
    """The unit ``new``, or ``held`` turned by ``max_angle_rad`` towards it when it is farther.

    Both unit vectors; the turn is on the great circle through them (``new`` exactly opposite to
    ``held`` has no such circle: ``held`` is returned).
    """
    hx, hy, hz = held
    ux, uy, uz = new
    c = ux * hx + uy * hy + uz * hz
    cos_max = math.cos(max_angle_rad) if max_angle_rad < math.pi else -1.0
    if c >= cos_max:
        return new
    wx, wy, wz = ux - c * hx, uy - c * hy, uz - c * hz  # the part of new across held
    norm = math.sqrt(wx * wx + wy * wy + wz * wz)
    if norm < 1e-12:
        return held
    ca, sa = cos_max, math.sin(max_angle_rad) / norm
    return (ca * hx + sa * wx, ca * hy + sa * wy, ca * hz + sa * wz)
