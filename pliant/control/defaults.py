"""The documented parameter set of the method, importable without a simulator.

One place for the numbers of ``docs/controller.md``: the admittance gains of eq. (1)–(3), the
force-follow of eq. (4), the wrench deadbands, the gated direction estimator (Sec. II-C, III-B),
the supervisor's limits, and defaults for ``v_d`` and ``T_MA`` inside the paper's ranges
(Sec. III-C). ``pliant.experiments`` builds every trial from these; a robot of one's own starts
from them too (``docs/robot.md``)::

    from pliant.control import defaults

    operator = defaults.operator(defaults.estimator(d0=[-1.0, 0.0, -1.0]))

The paper gives none of the gains ("chosen heuristically so that no contact instability
occurred", Sec. III-A); each value below says where it comes from. Numbers only: the robot's
own tool model (mass, centre of mass, grasp point), IK limits and joint gains stay the caller's.
"""

from __future__ import annotations

from pliant.control.admittance import TranslationalAdmittanceParams
from pliant.control.checks import ArrayLike
from pliant.control.estimator import DirectionEstimatorParams
from pliant.control.operator import DirectionSourceParams, OperatorParams
from pliant.control.probe import StallProbeParams
from pliant.control.rotation import RotationalFollowerParams
from pliant.control.supervisor import SupervisorParams
from pliant.control.wrench import WrenchConditioningParams

PAPER_V_D_RANGE_M_S = (0.01, 0.05)
"""The attractor speeds of the paper's trials, v_d ~ U[0.01, 0.05] m/s (Sec. III-C)."""

PAPER_T_MA_RANGE_S = (0.3, 1.0)
"""The SMA windows of the paper's trials, T_MA ~ U[0.3, 1.0] s (Sec. III-C)."""

V_D_M_S = 0.03
"""Default attractor speed v_d [m/s]: the middle of :data:`PAPER_V_D_RANGE_M_S` (``pliant run``'s
default)."""

T_MA_S = 0.5
"""Default SMA window T_MA [s], within :data:`PAPER_T_MA_RANGE_S`: smoother than 0.3 s, lagging
less than 1.0 s (the paper's Fig. 5; ``pliant run``'s default)."""

MASS_KG = 5.0
"""Virtual mass M of eq. (1) [kg]: with :data:`DAMPING_N_S_M` a 33 ms time constant, slow against
the 1 kHz loop (``docs/controller.md`` §3)."""

DAMPING_N_S_M = 150.0
"""Virtual damping D of eq. (1) [N·s/m]: how fast the hand yields across d, 1 N → 7 mm/s. Chosen
by the gain study (``pliant gains``, ``docs/controller.md`` §3): about four times the lowest D
that did not ring with the simulated grasp, above the 114 N·s/m that keeps a 1 N force error
under 5° of direction at 1 cm/s; the force across the path is linear in D."""

STIFFNESS_N_M = 300.0
"""Virtual stiffness K of eq. (1) [N/m], along d only with eq. (3): a 20 N latch is reached after
~7 cm of attractor travel (``docs/controller.md`` §3)."""

INERTIA_KG_M2 = 0.05
"""Virtual rotational inertia M_rot of eq. (4) [kg·m²] (``docs/controller.md`` §4)."""

ROTATIONAL_DAMPING_NM_S_RAD = 2.0
"""Virtual rotational damping D_rot of eq. (4) [N·m·s/rad]: 0.25 N·m turns the hand at the
0.125 rad/s of a door opened at 5 cm/s on a 0.4 m radius, half the moment at which the bar turns
in the fingers; four to eight times the onset of ringing with the simulated grasp (the gain
study, ``docs/controller.md`` §4)."""

FORCE_DEADBAND_N = 0.5
"""Deadband on the conditioned force norm [N]: with no stiffness across d the projected
admittance would integrate sensor noise into a slow drift of the hand (``docs/controller.md``
§1)."""

TORQUE_DEADBAND_NM = 0.05
"""Deadband on the conditioned moment norm [N·m], for the same reason as
:data:`FORCE_DEADBAND_N` in eq. (4)."""

CUTOFF_HZ = 100.0
"""Low-pass of the conditioned wrench [Hz]: the library's default (``docs/controller.md`` §1)."""

SUPERVISOR = SupervisorParams()
"""The supervisor's limits (``docs/controller.md`` §7): force 80 N, moment 10 N·m, stall below
2 mm/s for 2 s above 45 N rising less than 2 N, ticks of at most 10 ms, inputs at most 5 ms old,
an F/T sensor of ±400 N and ±40 N·m whose readings jump by at most 50 N and 5 N·m a sample,
joint velocities within ±10 rad/s (or m/s). Give it your own sensor's range."""


def translation(project: bool = True) -> TranslationalAdmittanceParams:
    """The admittance of eq. (1) with :data:`MASS_KG`, :data:`DAMPING_N_S_M` and
    :data:`STIFFNESS_N_M`, isotropic; ``project`` switches eq. (3)."""
    return TranslationalAdmittanceParams(
        mass_kg=MASS_KG, damping_n_s_m=DAMPING_N_S_M, stiffness_n_m=STIFFNESS_N_M, project=project
    )


def rotation() -> RotationalFollowerParams:
    """The force-follow of eq. (4) with :data:`INERTIA_KG_M2` and
    :data:`ROTATIONAL_DAMPING_NM_S_RAD`, isotropic."""
    return RotationalFollowerParams(
        inertia_kg_m2=INERTIA_KG_M2, damping_nm_s_rad=ROTATIONAL_DAMPING_NM_S_RAD
    )


def wrench_conditioning(
    tool_mass_kg: float = 0.0,
    tool_com_sensor_m: ArrayLike = (0.0, 0.0, 0.0),
    p_sensor_grasp_m: ArrayLike = (0.0, 0.0, 0.0),
) -> WrenchConditioningParams:
    """The wrench conditioning with :data:`CUTOFF_HZ`, :data:`FORCE_DEADBAND_N` and
    :data:`TORQUE_DEADBAND_NM`, for your tool: its mass [kg], its centre of mass and the grasp
    point in sensor coordinates (3,) [m] (:class:`~pliant.control.wrench.
    WrenchConditioningParams`)."""
    return WrenchConditioningParams(
        tool_mass_kg=tool_mass_kg,
        tool_com_sensor_m=tool_com_sensor_m,
        p_sensor_grasp_m=p_sensor_grasp_m,
        cutoff_hz=CUTOFF_HZ,
        force_deadband_n=FORCE_DEADBAND_N,
        torque_deadband_nm=TORQUE_DEADBAND_NM,
    )


def estimator(
    d0: ArrayLike,
    v_d_m_s: float = V_D_M_S,
    window_s: float = T_MA_S,
    nominal_dt_s: float = 1e-3,
    probe: bool = True,
) -> DirectionSourceParams:
    """The gated direction estimator (:meth:`DirectionEstimatorParams.gated`: speed gate
    0.4·v_d, 10 mm displacement gate, 1 rad/s turn limit) for the initial direction ``d0`` (3,),
    non-zero, whose hemisphere must be right (Sec. II-B); ``v_d_m_s`` must be the operator's.
    With ``probe`` (``gated``, ours) it is wrapped in the stall probe
    (:class:`~pliant.control.probe.StallProbeParams` with its defaults: from 40 N along ``d0``
    the held direction sweeps a cone about it that opens to 45° at 70 N, one turn in 2 s)."""
    gated = DirectionEstimatorParams.gated(window_s, d0, v_d_m_s, nominal_dt_s)
    return StallProbeParams(gated) if probe else gated


def quick_estimator(
    d0: ArrayLike,
    v_d_m_s: float = V_D_M_S,
    window_s: float = T_MA_S,
    nominal_dt_s: float = 1e-3,
) -> StallProbeParams:
    """The ``quick`` direction estimator in the stall probe, as :func:`estimator`: the gated
    estimator plus the coherence rule (:meth:`DirectionEstimatorParams.quick`: a window of at
    least 0.3 s whose smoothed motion has coherence >= 0.8 at >= 0.2·v_d, the hand doing
    positive work and no 40 N push yet, is trusted before the 10 mm of the displacement gate;
    docs/controller.md §2)."""
    return StallProbeParams(DirectionEstimatorParams.quick(window_s, d0, v_d_m_s, nominal_dt_s))


def operator(
    direction: DirectionSourceParams,
    v_d_m_s: float = V_D_M_S,
    project: bool = True,
    conditioning: WrenchConditioningParams | None = None,
) -> OperatorParams:
    """The task-space operator with the documented gains: :func:`translation` (eq. 1–3),
    :func:`rotation` (eq. 4) and ``conditioning`` (:func:`wrench_conditioning` of a massless
    tool when None), the attractor at ``v_d_m_s`` [m/s] along ``direction`` (e.g. :func:`estimator`,
    built for the same v_d)."""
    return OperatorParams(
        v_d_m_s=v_d_m_s,
        estimator=direction,
        translation=translation(project),
        rotation=rotation(),
        conditioning=wrench_conditioning() if conditioning is None else conditioning,
    )
