"""Compiled (numba) kernels of the whole-body IK's tick: steps 1–3 and the limit checks.

The numpy and Python-float code of :mod:`pliant.control.ik` and :mod:`pliant.control.dls` is
the readable reference and the test oracle; these kernels compute the same quantities, in the
same order where the order is exact, as machine code without numpy's per-call overhead:

- :func:`weighted_dls` is :func:`pliant.control.dls.weighted_dls` (steps 2 and 3 of the module
  docstring of :mod:`pliant.control.ik`): ``q̇ = q̇₀ + W⁻¹Jᵀ (J W⁻¹ Jᵀ + λ² I)⁻¹ (ẋ − J q̇₀)``
  with the damping proxy ``σ̃² = 1 / tr((J W⁻¹ Jᵀ + λ₀² I)⁻¹)``. numba's ``np.linalg`` needs
  SciPy, so the 6×6 solve is a Cholesky factorisation written here: ``A = L Lᵀ`` gives
  ``tr(A⁻¹) = ‖L⁻¹‖²_F`` and ``A⁻¹ r = L⁻ᵀ L⁻¹ r``. ``A`` is symmetric positive definite
  (``λ₀ > 0``), so no pivoting is needed; where rounding makes a pivot non-positive (a
  condition number near 1/eps) the result is NaN, which the supervisor's output check stops on.
- :func:`free_tick` is the fast path of :meth:`pliant.control.ik.WholeBodyIK.solve`: the
  null-space reference ``q̇₀`` (step 1: limit repulsion, posture, base follow, the
  self-collision repulsion, the clip), :func:`weighted_dls`, and in one pass the step-4 check
  (does a joint leave its position limits within dt) and the step-5 ratio ``max |q̇_i| / q̇_max,i``.

The constrained re-solve with rows (:func:`pliant.control.dls.constrained_dls`, an eigen-
decomposition) stays in numpy: it runs only on ticks where a collision row is violated.

Every kernel is compiled on first use and cached on disk (``cache=True``, in ``__pycache__``
beside this file, or ``NUMBA_CACHE_DIR``), so parallel workers load it rather than each
compile. The scratch arrays are the caller's (:class:`CompiledTick`): a tick allocates only
the ``q̇`` it returns. Importing this module imports numba; :mod:`pliant.control.ik` imports it only
when the compiled path is selected (``PLIANT_KERNELS``, :func:`pliant.control.ik.
compiled_by_default`).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from pliant.control.dls import Damping
from pliant.control.kinematics import HandKinematics


@numba.njit(cache=True, nogil=True)
def _inverse_cholesky_factor(A: np.ndarray, L_inv: np.ndarray) -> float:
    """``L_inv`` ← ``L⁻¹`` for ``A = L Lᵀ`` (k, k) symmetric positive definite; returns
    ``tr(A⁻¹) = ‖L⁻¹‖²_F``, or NaN (and NaN in ``L_inv``) if a pivot is not positive.

    ``L`` is built in the upper triangle of ``L_inv`` transposed (``L_inv[j, i]`` for i ≥ j
    holds ``L[i, j]``) and inverted in place column by column: no scratch beyond ``L_inv``.
    """
    k = A.shape[0]
    # Cholesky–Banachiewicz: L[i, j] = (A[i, j] − Σ_{p<j} L[i, p] L[j, p]) / L[j, j], stored
    # transposed in the upper triangle.
    for i in range(k):
        for j in range(i + 1):
            s = A[i, j]
            for p in range(j):
                s -= L_inv[p, i] * L_inv[p, j]
            if i == j:
                if not s > 0.0:  # not positive definite to working precision (or NaN)
                    L_inv[:, :] = math.nan
                    return math.nan
                L_inv[j, i] = math.sqrt(s)
            else:
                L_inv[j, i] = s / L_inv[j, j]
    # Forward substitution L X = I column by column into the lower triangle; X[i, j] depends on
    # L[i, p] (upper triangle, transposed) and X[p, j] for j ≤ p < i.
    trace = 0.0
    for j in range(k):
        for i in range(j, k):
            s = 1.0 if i == j else 0.0
            for p in range(j, i):
                s -= L_inv[p, i] * L_inv[p, j]
            L_inv[i, j] = s / L_inv[i, i]
    for i in range(k):
        for j in range(i + 1, k):
            L_inv[i, j] = 0.0
        for j in range(i + 1):
            trace += L_inv[i, j] * L_inv[i, j]
    return trace


@numba.njit(cache=True, nogil=True)
def weighted_dls(
    J: np.ndarray,
    weight_inv: np.ndarray,
    qdot_0: np.ndarray,
    twist: np.ndarray,
    constants: np.ndarray,
    qdot: np.ndarray,
    matrices: np.ndarray,
    r: np.ndarray,
) -> None:
    """``q̇ = q̇₀ + J⁺(ẋ − J q̇₀)`` into ``qdot`` (n,): :func:`pliant.control.dls.weighted_dls`.

    ``J`` (6, n), ``weight_inv`` (n,) the diagonal of W⁻¹ (a zero holds that joint at
    ``qdot_0``), ``qdot_0`` (n,), ``twist`` (6,), ``constants`` (≥ 3,) starting with
    ``(λ₀², λ_max², ε²)``; ``matrices`` (2, 6, 6) and ``r`` (6,) are scratch.
    """
    n = J.shape[1]
    A = matrices[0]  # J W⁻¹ Jᵀ + λ² I
    L_inv = matrices[1]  # the inverse of its Cholesky factor
    damping_sq, damping_max_sq, threshold_sq = constants[0], constants[1], constants[2]
    for i in range(6):
        for k in range(i + 1):
            s = 0.0
            for j in range(n):
                s += J[i, j] * weight_inv[j] * J[k, j]
            A[i, k] = s
            A[k, i] = s
        A[i, i] += damping_sq
    sigma_sq = 1.0 / _inverse_cholesky_factor(A, L_inv)  # σ̃² (step 3)
    if sigma_sq < threshold_sq:
        extra = damping_max_sq * (1.0 - sigma_sq / threshold_sq)
        for i in range(6):
            A[i, i] += extra
        _inverse_cholesky_factor(A, L_inv)
    # r ← L⁻¹ (ẋ − J q̇₀); then y = L⁻ᵀ r, one entry at a time, and q̇ = q̇₀ + W⁻¹ Jᵀ y.
    for i in range(6):
        s = twist[i]
        for j in range(n):
            s -= J[i, j] * qdot_0[j]
        r[i] = s
    for i in range(5, -1, -1):  # L⁻¹ is lower triangular: row i needs r[0..i] only
        s = 0.0
        for p in range(i + 1):
            s += L_inv[i, p] * r[p]
        r[i] = s
    for j in range(n):
        qdot[j] = 0.0
    for p in range(6):
        y_p = 0.0
        for i in range(p, 6):
            y_p += L_inv[i, p] * r[i]
        for j in range(n):
            qdot[j] += y_p * J[p, j]
    for j in range(n):
        qdot[j] = qdot_0[j] + qdot[j] * weight_inv[j]


@numba.njit(cache=True, nogil=True)
def free_tick(
    J: np.ndarray,
    q: np.ndarray,
    twist: np.ndarray,
    p_hand: np.ndarray,
    repulsion: np.ndarray,
    dt: float,
    heading_error: float,
    joints: np.ndarray,
    constants: np.ndarray,
    qdot: np.ndarray,
    matrices: np.ndarray,
    vectors: np.ndarray,
) -> tuple[bool, float]:
    """Steps 1–3 of :meth:`pliant.control.ik.WholeBodyIK.solve` into ``qdot`` (n,), the
    reference ``q̇₀`` into ``vectors[6:]``; returns (a joint crosses a position limit within
    ``dt``, the step-5 ratio ``max |q̇_i| / q̇_max,i`` of the joints before the first crossing).

    Inputs: ``J`` (6, n), ``q`` (n,) [m, rad], ``twist`` (6,) [m/s, rad/s], ``p_hand`` (3,) the
    hand's world position [m], ``repulsion`` (n,) added to q̇₀ before its clip (zeros for
    none), ``dt`` [s], ``heading_error`` the wrapped yaw error of the base follow [rad].
    Tables (:class:`CompiledTick`): ``joints`` (n, 11), per joint q_lower, q_upper, the
    repulsion band edges, q_comfort, k_limit, k_posture, the clip −q̇_max/2 and q̇_max/2 of
    q̇₀, 1/q̇_max and the diagonal of W⁻¹; ``constants`` (6,) λ₀², λ_max², ε², then x_b [m],
    y_b [m], k_b [1/s] of the base follow (k_b = 0: none). Scratch: ``matrices`` (2, 6, 6),
    ``vectors`` (6 + n,). The comparisons are those of the reference (``np.maximum`` and
    ``np.minimum``: a tie gives the second operand).
    """
    n = q.shape[0]
    qdot_0 = vectors[6:]
    for i in range(n):
        q_i = q[i]
        # limit repulsion (band edge − q) k_limit, then posture (q_comfort − q) k_posture
        up = (joints[i, 2] - q_i) * joints[i, 5]
        if up <= 0.0:
            up = 0.0
        down = (joints[i, 3] - q_i) * joints[i, 5]
        v = (up if up < down else down) + (joints[i, 4] - q_i) * joints[i, 6]
        if v <= joints[i, 7]:
            v = joints[i, 7]
        elif v >= joints[i, 8]:
            v = joints[i, 8]
        qdot_0[i] = v
    gain = constants[5]
    if gain != 0.0:  # the base follow (ik.WholeBodyIK._base_follow)
        hx, hy = constants[3], constants[4]
        c, s = math.cos(q[2]), math.sin(q[2])
        rates = (
            gain * (p_hand[0] - c * hx + s * hy - q[0]),
            gain * (p_hand[1] - s * hx - c * hy - q[1]),
            gain * heading_error,
        )
        for i in range(3):
            v = qdot_0[i] + rates[i]
            if joints[i, 7] > v:  # Python's max(v, low), then min(·, high)
                v = joints[i, 7]
            if joints[i, 8] < v:
                v = joints[i, 8]
            qdot_0[i] = v
    for i in range(n):
        if repulsion[i] != 0.0:  # np.clip(q̇₀ + repulsion, −q̇_max/2, q̇_max/2)
            v = qdot_0[i] + repulsion[i]
            if v < joints[i, 7]:
                v = joints[i, 7]
            if v > joints[i, 8]:
                v = joints[i, 8]
            qdot_0[i] = v
    weighted_dls(J, joints[:, 10], qdot_0, twist, constants, qdot, matrices, vectors[:6])
    ratio = -math.inf
    for i in range(n):
        step = qdot[i] * dt
        if step < joints[i, 0] - q[i] or step > joints[i, 1] - q[i]:
            return True, ratio
        r = abs(qdot[i]) * joints[i, 9]
        if r > ratio or ratio == -math.inf:
            ratio = r
    return False, ratio


class CompiledTick:
    """The compiled path of one :class:`pliant.control.ik.WholeBodyIK`: its tables as arrays,
    its scratch (so not for two threads at once), and the kernels called with them.

    Args:
        joints: (n, 10) per joint the first ten columns of :func:`free_tick`'s ``joints``.
        weight_inv: (n,) the diagonal of W⁻¹.
        damping: the damping of the solves.
        follow: (x_b [m], y_b [m], k_b [1/s]) of the base follow, or None for none.
    """

    def __init__(
        self,
        joints: np.ndarray,
        weight_inv: np.ndarray,
        damping: Damping,
        follow: tuple[float, float, float] | None,
    ) -> None:
        n = joints.shape[0]
        self._joints = np.column_stack((joints, weight_inv))  # (n, 11)
        self._constants = np.array(
            (
                damping.damping_sq,
                damping.damping_max_sq,
                damping.threshold_sq,
                *((0.0, 0.0, 0.0) if follow is None else follow),
            )
        )  # (6,)
        self._no_repulsion = np.zeros(n)  # (n,)
        self._matrices = np.empty((2, 6, 6))  # scratch: A and L⁻¹
        self._vectors = np.empty(6 + n)  # scratch: r, then q̇₀
        self._qdot_0 = self._vectors[6:]  # (n,) view

    def free_tick(
        self,
        kin: HandKinematics,
        q: np.ndarray,
        twist: np.ndarray,
        dt: float,
        repulsion: np.ndarray | None,
        heading: float | None,
    ) -> tuple[np.ndarray, np.ndarray, bool, float]:
        """:meth:`pliant.control.ik.WholeBodyIK._free_tick` through :func:`free_tick`: ``q̇₀``
        (n,; the scratch's, valid until the next call), ``q̇`` (n,; fresh), whether a joint
        crosses a position limit within ``dt`` [s] and the step-5 ratio."""
        heading_error = 0.0
        if heading is not None:
            heading_error = math.remainder(heading - float(q[2]), math.tau)  # wrapped to [−π, π]
        qdot = np.empty(q.shape[0])
        crossing, ratio = free_tick(
            kin.J_world,
            q,
            twist,
            kin.p_world_hand,
            self._no_repulsion if repulsion is None else repulsion,
            dt,
            heading_error,
            self._joints,
            self._constants,
            qdot,
            self._matrices,
            self._vectors,
        )
        return self._qdot_0, qdot, crossing, ratio

    def weighted_dls(
        self, J: np.ndarray, weight_inv: np.ndarray, qdot_0: np.ndarray, twist: np.ndarray
    ) -> np.ndarray:
        """:func:`pliant.control.dls.weighted_dls` through :func:`weighted_dls`: ``q̇`` (n,),
        for ``J`` (6, n), ``weight_inv`` (n,), ``qdot_0`` (n,), ``twist`` (6,)."""
        qdot = np.empty(J.shape[1])
        vectors = self._vectors
        weighted_dls(
            J, weight_inv, qdot_0, twist, self._constants, qdot, self._matrices, vectors[:6]
        )
        return qdot
