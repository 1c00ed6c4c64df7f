"""The damped least-squares solves of the whole-body IK (:mod:`pliant.control.ik`, steps 2–4).

``weighted_dls`` is the task alone, ``q̇₀ + J⁺(ẋ − J q̇₀)`` with the damped weighted
pseudo-inverse ``J⁺ = W⁻¹Jᵀ (J W⁻¹ Jᵀ + λ² I)⁻¹``; ``constrained_dls`` first meets equality rows
``C q̇ = c`` (the inequality rows the IK had to enforce) and solves the task in their null
space. The damping ``λ² = λ₀² + λ_max² (1 − σ̃²/ε²)`` below ``σ̃ < ε`` is that of Sec. II-B's
instantaneous inverse kinematics made singularity-robust (Nakamura and Hanafusa 1986); the
module docstring of :mod:`pliant.control.ik` has the formulas.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from pliant.control import checks

_EYE6 = checks.frozen(np.eye(6))
ROW_DAMPING = 1e-10
"""μ of the rows' ``M = C W⁻¹ Cᵀ + μ I``, against dependent rows."""


class Damping(NamedTuple):
    """The damping of the solves, precomputed."""

    damping_eye: np.ndarray  # (6, 6) λ₀² I
    damping_sq: float  # λ₀²
    damping_max_sq: float  # λ_max²
    threshold_sq: float  # ε²

    @classmethod
    def of(cls, damping: float, damping_max: float, threshold: float) -> Damping:
        """From λ₀, λ_max and ε (validated by :class:`pliant.control.ik.WholeBodyIKParams`)."""
        return cls(checks.frozen(damping**2 * np.eye(6)), damping**2, damping_max**2, threshold**2)


def damped_inverse(A: np.ndarray, damping: Damping) -> np.ndarray:
    """``(A + λ² I)⁻¹`` for ``A`` (6, 6) that already holds λ₀² I (step 3), in place.

    The proxy ``σ̃² = 1 / tr((A)⁻¹)`` of the smallest squared singular value comes with the
    inverse; a second inverse is needed only when ``σ̃ < ε``.
    """
    A_inv = np.linalg.inv(A)
    sigma_sq = 1.0 / sum(A_inv.diagonal().tolist())  # σ̃² (the trace, without a numpy call)
    threshold_sq = damping.threshold_sq
    if sigma_sq < threshold_sq:
        A += (damping.damping_max_sq * (1.0 - sigma_sq / threshold_sq)) * _EYE6
        A_inv = np.linalg.inv(A)
    return A_inv


def weighted_dls(
    J: np.ndarray,
    weight_inv: np.ndarray,
    qdot_0: np.ndarray,
    twist: np.ndarray,
    damping: Damping,
) -> np.ndarray:
    """``q̇₀ + J⁺(ẋ − J q̇₀)`` with the damped weighted pseudo-inverse (steps 2 and 3).

    ``J`` (6, n), ``weight_inv`` (n,) the diagonal of W⁻¹, ``qdot_0`` (n,), ``twist`` (6,). A
    zero in ``weight_inv`` removes that joint from the task: its ``q̇`` stays ``q̇₀``.
    """
    JW = J * weight_inv  # (6, n) J W⁻¹
    A = JW.dot(J.T)  # (6, 6) J W⁻¹ Jᵀ
    A += damping.damping_eye
    return qdot_0 + damped_inverse(A, damping).dot(twist - J.dot(qdot_0)).dot(JW)


def constrained_dls(
    J: np.ndarray,
    weight_inv: np.ndarray,
    qdot_0: np.ndarray,
    twist: np.ndarray,
    C: np.ndarray,
    c: np.ndarray,
    damping: Damping,
) -> np.ndarray:
    """Step 4 with rows: ``C q̇ = c`` first, the task in its null space.

    ``C`` (k, n), ``c`` (k,); zeros in ``weight_inv`` hold joints at ``qdot_0``. A row that
    takes a task direction leaves the task singular in that direction only, so the damping of
    step 3 is applied per eigen-direction of ``J P``.
    """
    CW = C * weight_inv  # (k, n) C W⁻¹
    M_inv = _eigen_damped_inverse(CW.dot(C.T), damping, ROW_DAMPING)  # (k, k)
    y = qdot_0 + M_inv.dot(c - C.dot(qdot_0)).dot(CW)  # (n,)
    JW = J * weight_inv  # (6, n)
    P = JW - JW.dot(C.T).dot(M_inv.dot(CW))  # (6, n) (N W⁻¹ Jᵀ)ᵀ
    A_inv = _eigen_damped_inverse(P.dot(J.T), damping, damping.damping_sq)  # (J N W⁻¹ Jᵀ)⁻¹
    return y + A_inv.dot(twist - J.dot(y)).dot(P)


def _eigen_damped_inverse(A: np.ndarray, damping: Damping, floor_sq: float) -> np.ndarray:
    """``(A + Λ)⁻¹`` for a symmetric positive semi-definite ``A`` (k, k), damped per
    eigen-direction: ``floor_sq``, plus ``λ_max² (1 − σ²/ε²)`` where its eigenvalue σ² < ε².

    For the task (``J N W⁻¹ Jᵀ``) a row that takes a task direction leaves it singular in that
    direction only. For the rows (``C W⁻¹ Cᵀ``) nearly dependent rows that ask slightly
    different rates (two probes of the base before one panel) would otherwise ask a huge
    joint rate for the difference: damped, they get a least-squares compromise.
    """
    sigma_sq, U = np.linalg.eigh(A)  # ascending σ², (k, k)
    sigma_sq = np.maximum(sigma_sq, 0.0)
    threshold_sq = damping.threshold_sq
    damping_sq = np.where(
        sigma_sq < threshold_sq,
        floor_sq + damping.damping_max_sq * (1.0 - sigma_sq / threshold_sq),
        floor_sq,
    )
    return (U / (sigma_sq + damping_sq)).dot(U.T)
