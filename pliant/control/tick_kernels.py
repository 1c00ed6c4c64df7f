"""Compiled (numba) kernels of the tick beside the IK: the SMA and the direction estimate, the
F/T conditioning, the admittance (eq. 1–3), the force-follow (eq. 4), the force split, the
operator's whole tick fused from them, and the joint PD (the supervisor's checks:
:mod:`pliant.control.check_kernels`).

The reference is the Python-float and numpy code of :mod:`pliant.control.sma`,
:mod:`~pliant.control.estimator`, :mod:`~pliant.control.wrench`,
:mod:`~pliant.control.admittance`, :mod:`~pliant.control.rotation`,
:mod:`~pliant.control.operator` and :mod:`~pliant.control.joint_pd`; each kernel here is that
code line for line (the same operations in the same order, so the same bits: numba does not
fuse a multiply and an add), on the block's state held in arrays instead of Python floats and
lists, since a kernel call costs a fraction of a microsecond and a Python float operation tens
of nanoseconds. The blocks choose at construction (``compiled``, :mod:`pliant.control.paths`);
their methods keep their signatures on both paths. ``tests/control/test_tick_kernels.py``
checks each kernel against its reference.

State layouts (the blocks own the arrays; a kernel updates them in place):

- SMA (:func:`sma_step`): ``ring`` (size + 1, buffer): row 0 the sample periods, rows 1.. the
  samples times their periods; ``sums`` (size + 1,): Σ dt, then Σ v dt; ``ints`` (3,) int64:
  the ring index of the oldest sample, the number of samples, the ring's capacity (≤ buffer).
- Estimator (:func:`estimator_step`): ``constants`` (14,): window [s], deadzone² [m²/s²], min
  speed² [m²/s²], min displacement² [m²], reject reversal (1/0), reject retreat (1/0), max turn
  rate [rad/s] (inf: none), min dot, min coherence (0: no coherence rule), the rule's min
  speed² [m²/s²], 1 / τ_c [1/s], the rule's max push [N], its window T_c and the time from
  which it judges [s], the cosine its window and the SMA must reach (-1: no check);
  ``state`` (30,): net displacement
  (3) [m], held direction (3), trusted (1/0), displacement gate open (1/0), the samples (8:
  the deadzoned velocity, the SMA's, then with the coherence rule ṡ, |ṡ| and f · ṗ_m: all 8
  the rule's window's), the low-pass ṡ (3) [m/s], the rule's window mean (8), the time since
  reset [s], the coherence, the rule off by the push (1/0). The SMA's ring has 4 rows, the
  rule's window's 9 (:func:`sma_step`'s layout each).

Every kernel is compiled on first use and cached on disk (``cache=True``), as those of
:mod:`pliant.control.kernels`. Importing this module imports numba.
"""

from __future__ import annotations

import math

import numba
import numpy as np

UPDATED = 1
"""Bit of :func:`estimator_step`'s result: the held direction changed (``state[3:6]``)."""
GREW = 2
"""Bit of :func:`sma_step`'s and :func:`estimator_step`'s result: the ring's capacity doubled up
to its buffer; the owner gives it a buffer twice the capacity before the next step."""
TRUSTED = 4
"""Bit of :func:`estimator_step`'s result: the direction comes from the measurement."""
JUDGED_GREW = 8
"""Bit of :func:`estimator_step`'s result: as :data:`GREW`, for the coherence rule's window."""


@numba.njit(cache=True, nogil=True)
def fsum(values: np.ndarray) -> float:
    """``math.fsum(values)`` (1-d, finite): the correctly rounded sum, CPython's algorithm
    (Shewchuk's partials, then the half-even correction across them). A non-finite value
    gives the plain sum (inf or NaN)."""
    n_values = values.shape[0]
    partials = np.empty(n_values + 1)
    n = 0
    for index in range(n_values):
        x = values[index]
        if not math.isfinite(x):
            return np.sum(values)
        i = 0
        for j in range(n):
            y = partials[j]
            if abs(x) < abs(y):
                x, y = y, x
            hi = x + y
            yr = hi - x
            lo = y - yr
            if lo != 0.0:
                partials[i] = lo
                i += 1
            x = hi
        n = i
        if x != 0.0:
            partials[n] = x
            n += 1
    hi = 0.0
    lo = 0.0
    if n > 0:
        n -= 1
        hi = partials[n]
        while n > 0:  # from the top, until the sum becomes inexact
            x = hi
            n -= 1
            y = partials[n]
            hi = x + y
            yr = hi - x
            lo = y - yr
            if lo != 0.0:
                break
        if n > 0 and ((lo < 0.0 and partials[n - 1] < 0.0) or (lo > 0.0 and partials[n - 1] > 0.0)):
            y = lo * 2.0  # half-even rounding across the partials
            x = hi + y
            yr = x - hi
            if y == yr:
                hi = x
    return hi


@numba.njit(cache=True, nogil=True)
def sma_step(
    dt: float,
    values: np.ndarray,
    window_s: float,
    ring: np.ndarray,
    sums: np.ndarray,
    ints: np.ndarray,
    mean: np.ndarray,
) -> int:
    """:meth:`pliant.control.sma.MovingAverage.step`: add ``values`` (size,) held over
    ``dt`` [s], the mean over the window into ``mean`` (size,); :data:`GREW` or 0."""
    size = values.shape[0]
    head, count, capacity = ints[0], ints[1], ints[2]
    total = sums[0] + dt
    while count and total - 0.5 * ring[0, head] > window_s:
        total -= ring[0, head]
        for k in range(size):
            sums[k + 1] -= ring[k + 1, head]
        head = head + 1 if head + 1 < capacity else 0
        count -= 1
    if count == 0:  # drop any round-off left in the sums
        total = dt
        for k in range(size):
            sums[k + 1] = 0.0
    elif count == capacity:  # full: double the ring, oldest sample first
        old = ring[:, :capacity].copy()
        ring[:, : capacity - head] = old[:, head:]
        ring[:, capacity - head : capacity] = old[:, :head]
        ring[:, capacity : 2 * capacity] = 0.0
        head = 0
        capacity *= 2
    write = head + count
    if write >= capacity:
        write -= capacity
    ring[0, write] = dt
    for k in range(size):
        x = values[k] * dt
        ring[k + 1, write] = x
        sums[k + 1] += x
    count += 1
    if write == capacity - 1:  # the write index wraps: the window is ring[:, head:capacity]
        total = fsum(ring[0, head:capacity])
        for k in range(size):
            sums[k + 1] = fsum(ring[k + 1, head:capacity])
    ints[0], ints[1], ints[2] = head, count, capacity
    sums[0] = total
    inv_total = 1.0 / total
    for k in range(size):
        mean[k] = sums[k + 1] * inv_total
    return GREW if ring.shape[1] < 2 * capacity else 0


@numba.njit(cache=True, nogil=True)
def turned_towards(
    hx: float, hy: float, hz: float, ux: float, uy: float, uz: float, max_angle_rad: float
) -> tuple[float, float, float]:
    """:func:`pliant.control.estimator._turned_towards` on floats: the unit ``u``, or the unit
    ``h`` turned by ``max_angle_rad`` towards it when it is farther."""
    c = ux * hx + uy * hy + uz * hz
    cos_max = math.cos(max_angle_rad) if max_angle_rad < math.pi else -1.0
    if c >= cos_max:
        return ux, uy, uz
    wx, wy, wz = ux - c * hx, uy - c * hy, uz - c * hz  # the part of u across h
    norm = math.sqrt(wx * wx + wy * wy + wz * wz)
    if norm < 1e-12:
        return hx, hy, hz
    ca, sa = cos_max, math.sin(max_angle_rad) / norm
    return ca * hx + sa * wx, ca * hy + sa * wy, ca * hz + sa * wz


@numba.njit(cache=True, nogil=True)
def estimator_step(
    dt: float,
    v: np.ndarray,
    f: np.ndarray,
    constants: np.ndarray,
    ring: np.ndarray,
    sums: np.ndarray,
    ints: np.ndarray,
    judged_ring: np.ndarray,
    judged_sums: np.ndarray,
    judged_ints: np.ndarray,
    state: np.ndarray,
    v_filtered: np.ndarray,
) -> int:
    """:meth:`pliant.control.estimator.DirectionEstimator.step` for the measured velocity
    ``v`` (3,) [m/s] and the contact force ``f`` (3,) [N] (read by the coherence rule only):
    ṗ_filt into ``v_filtered`` (3,), the direction into ``state[3:6]`` (module docstring for
    the layouts; the ``judged_*`` arrays are the coherence rule's window, unread without the
    rule); the bits :data:`UPDATED`, :data:`GREW`, :data:`TRUSTED`, :data:`JUDGED_GREW`."""
    vx, vy, vz = v[0], v[1], v[2]
    state[0] += vx * dt
    state[1] += vy * dt
    state[2] += vz * dt
    if state[7] == 0.0 and (
        state[0] * state[0] + state[1] * state[1] + state[2] * state[2] >= constants[3]
    ):
        state[7] = 1.0
    sample = state[8:16]  # ṗ_m for the SMA, then all 8 for the coherence rule's window
    if vx * vx + vy * vy + vz * vz < constants[1]:  # Sec. III-B deadzone
        sample[0], sample[1], sample[2] = 0.0, 0.0, 0.0
    else:
        sample[0], sample[1], sample[2] = vx, vy, vz
    coherent = False
    if constants[8] > 0.0:  # DirectionEstimator._coherent_step
        state[27] += dt
        a = -math.expm1(-dt * constants[10])
        state[16] += a * (sample[0] - state[16])
        state[17] += a * (sample[1] - state[17])
        state[18] += a * (sample[2] - state[18])
        sx, sy, sz = state[16], state[17], state[18]
        px, py, pz = sample[0], sample[1], sample[2]
        sample[3], sample[4], sample[5] = sx, sy, sz
        sample[6] = math.sqrt(sx * sx + sy * sy + sz * sz)
        sample[7] = f[0] * px + f[1] * py + f[2] * pz  # the environment's power on the hand
        if -(f[0] * state[3] + f[1] * state[4] + f[2] * state[5]) >= constants[11]:
            state[29] = 1.0
        status = sma_step(dt, sample[0:3], constants[0], ring, sums, ints, v_filtered)
        mean = state[19:27]
        if sma_step(dt, sample, constants[12], judged_ring, judged_sums, judged_ints, mean):
            status |= JUDGED_GREW
        mvx, mvy, mvz = mean[0], mean[1], mean[2]
        mx, my, mz, path = mean[3], mean[4], mean[5], mean[6]
        net = math.sqrt(mx * mx + my * my + mz * mz)
        state[28] = min(1.0, net / path) if path > 0.0 else 0.0
        coherent = (
            state[29] == 0.0
            and state[27] >= constants[12]
            and path > 0.0
            and net >= constants[8] * path
            and mvx * mvx + mvy * mvy + mvz * mvz >= constants[9]
            and mean[7] < 0.0
        )
        if coherent and constants[13] > -1.0:  # the SMA sees the same motion
            ax, ay, az = v_filtered[0], v_filtered[1], v_filtered[2]
            dot = ax * mvx + ay * mvy + az * mvz
            norms = math.sqrt((ax * ax + ay * ay + az * az) * (mvx * mvx + mvy * mvy + mvz * mvz))
            coherent = dot > 0.0 and dot >= constants[13] * norms
    else:
        status = sma_step(dt, sample[0:3], constants[0], ring, sums, ints, v_filtered)
    if state[7] != 0.0 or coherent:
        fx, fy, fz = v_filtered[0], v_filtered[1], v_filtered[2]
        speed_sq = fx * fx + fy * fy + fz * fz
        if not (state[7] != 0.0 and speed_sq >= constants[2]) and coherent:
            fx, fy, fz = state[19], state[20], state[21]  # what the rule judged
            speed_sq = fx * fx + fy * fy + fz * fz
        if coherent or speed_sq >= constants[2]:
            inv = 1.0 / math.sqrt(speed_sq)
            ux, uy, uz = fx * inv, fy * inv, fz * inv  # d_filt of Sec. II-C
            hx, hy, hz = state[3], state[4], state[5]
            turn_ok = constants[4] == 0.0 or ux * hx + uy * hy + uz * hz >= constants[7]
            retreat = constants[5] != 0.0 and ux * state[0] + uy * state[1] + uz * state[2] < 0.0
            if turn_ok and not retreat:
                if state[6] != 0.0 and constants[6] < math.inf:
                    ux, uy, uz = turned_towards(hx, hy, hz, ux, uy, uz, constants[6] * dt)
                state[3], state[4], state[5] = ux, uy, uz
                state[6] = 1.0
                status |= UPDATED
    if state[6] != 0.0:
        status |= TRUSTED
    return status


@numba.njit(cache=True, nogil=True)
def admittance_step(
    dt: float,
    wrench: np.ndarray,
    direction: np.ndarray,
    v_d_m_s: float,
    K: np.ndarray,
    D: np.ndarray,
    M_inv: np.ndarray,
    project: bool,
    state: np.ndarray,
    out: np.ndarray,
) -> None:
    """:meth:`pliant.control.admittance.TranslationalAdmittance.advance`: the force
    ``wrench[:3]`` [N] and the unit ``direction`` (3,); ``K``, ``D``, ``M_inv`` (3, 3);
    ``state`` (6,) (Δp [m], Δṗ [m/s]) advanced in place; ṗ_c [m/s] into ``out[:3]``."""
    fx, fy, fz = wrench[0], wrench[1], wrench[2]
    dx, dy, dz = direction[0], direction[1], direction[2]
    px, py, pz, vx, vy, vz = state[0], state[1], state[2], state[3], state[4], state[5]
    if project:  # K Δp̂ with Δp̂ = d (dᵀ Δp), |d| = 1: eq. (3) in the stiffness term
        s = dx * px + dy * py + dz * pz
        sx = (K[0, 0] * dx + K[0, 1] * dy + K[0, 2] * dz) * s
        sy = (K[1, 0] * dx + K[1, 1] * dy + K[1, 2] * dz) * s
        sz = (K[2, 0] * dx + K[2, 1] * dy + K[2, 2] * dz) * s
    else:
        sx = K[0, 0] * px + K[0, 1] * py + K[0, 2] * pz
        sy = K[1, 0] * px + K[1, 1] * py + K[1, 2] * pz
        sz = K[2, 0] * px + K[2, 1] * py + K[2, 2] * pz
    rx = fx - (D[0, 0] * vx + D[0, 1] * vy + D[0, 2] * vz) - sx  # f − D Δṗ − K Δp̂
    ry = fy - (D[1, 0] * vx + D[1, 1] * vy + D[1, 2] * vz) - sy
    rz = fz - (D[2, 0] * vx + D[2, 1] * vy + D[2, 2] * vz) - sz
    vx += dt * (M_inv[0, 0] * rx + M_inv[0, 1] * ry + M_inv[0, 2] * rz)
    vy += dt * (M_inv[1, 0] * rx + M_inv[1, 1] * ry + M_inv[1, 2] * rz)
    vz += dt * (M_inv[2, 0] * rx + M_inv[2, 1] * ry + M_inv[2, 2] * rz)
    px += dt * vx
    py += dt * vy
    pz += dt * vz
    state[0], state[1], state[2], state[3], state[4], state[5] = px, py, pz, vx, vy, vz
    out[0] = v_d_m_s * dx + vx
    out[1] = v_d_m_s * dy + vy
    out[2] = v_d_m_s * dz + vz


@numba.njit(cache=True, nogil=True)
def follower_step(
    dt: float,
    wrench: np.ndarray,
    D: np.ndarray,
    M_inv: np.ndarray,
    omega: np.ndarray,
    out: np.ndarray,
) -> None:
    """:meth:`pliant.control.rotation.RotationalFollower.advance`: the moment ``wrench[3:6]``
    [N·m]; ``D``, ``M_inv`` (3, 3); ω_d (3,) [rad/s] advanced in ``omega`` and into
    ``out[3:6]``."""
    mx, my, mz = wrench[3], wrench[4], wrench[5]
    wx, wy, wz = omega[0], omega[1], omega[2]
    rx = mx - (D[0, 0] * wx + D[0, 1] * wy + D[0, 2] * wz)  # m − D_rot ω
    ry = my - (D[1, 0] * wx + D[1, 1] * wy + D[1, 2] * wz)
    rz = mz - (D[2, 0] * wx + D[2, 1] * wy + D[2, 2] * wz)
    omega[0] = out[3] = wx + dt * (M_inv[0, 0] * rx + M_inv[0, 1] * ry + M_inv[0, 2] * rz)
    omega[1] = out[4] = wy + dt * (M_inv[1, 0] * rx + M_inv[1, 1] * ry + M_inv[1, 2] * rz)
    omega[2] = out[5] = wz + dt * (M_inv[2, 0] * rx + M_inv[2, 1] * ry + M_inv[2, 2] * rz)


@numba.njit(cache=True, nogil=True)
def force_split(wrench: np.ndarray, direction: np.ndarray, f_perp: np.ndarray) -> float:
    """The force ``wrench[:3]`` along the unit ``direction`` (3,), returned [N], and across it
    into ``f_perp`` (3,) [N] (the diagnostics of :meth:`pliant.control.operator.
    MechanismOperator.advance`; the reference's ``d · f`` is numpy's BLAS dot, which may round
    the last bit differently)."""
    dx, dy, dz = direction[0], direction[1], direction[2]
    fx, fy, fz = wrench[0], wrench[1], wrench[2]
    f_par = dx * fx + dy * fy + dz * fz
    f_perp[0] = fx - f_par * dx
    f_perp[1] = fy - f_par * dy
    f_perp[2] = fz - f_par * dz
    return f_par


@numba.njit(cache=True, nogil=True)
def _shrink(h: np.ndarray, i: int, delta: float) -> None:
    """:func:`pliant.control.wrench._shrink`: the norm deadband on ``h[i:i + 3]`` in place."""
    x, y, z = h[i], h[i + 1], h[i + 2]
    norm = math.sqrt(x * x + y * y + z * z)
    scale = (norm - delta) / norm if norm > delta else 0.0
    h[i] = x * scale
    h[i + 1] = y * scale
    h[i + 2] = z * scale


@numba.njit(cache=True, nogil=True)
def condition_step(
    dt: float, reading: np.ndarray, R: np.ndarray, state: np.ndarray, out: np.ndarray
) -> None:
    """:meth:`pliant.control.wrench.WrenchConditioner.step`: the raw reading (6,) [N, N·m] at
    the sensor orientation ``R`` (3, 3) → the wrench on the hand into ``out[:6]``. ``state``
    (27,): bias (6), tool weight (3), tool centre of mass (3), grasp point (3), ω_c [rad/s]
    (< 0: no low-pass), the force and moment deadbands, the dt of the cached gain (NaN: none),
    that gain, whether the low-pass holds a value (1/0), the low-pass value (6)."""
    fx, fy, fz, mx, my, mz = reading[0], reading[1], reading[2], reading[3], reading[4], reading[5]
    r00, r01, r02 = R[0, 0], R[0, 1], R[0, 2]
    r10, r11, r12 = R[1, 0], R[1, 1], R[1, 2]
    r20, r21, r22 = R[2, 0], R[2, 1], R[2, 2]
    wx, wy, wz = state[6], state[7], state[8]
    gx = r00 * wx + r10 * wy + r20 * wz  # tool weight in sensor coordinates: Rᵀ w
    gy = r01 * wx + r11 * wy + r21 * wz
    gz = r02 * wx + r12 * wy + r22 * wz
    fx = fx - state[0] - gx  # contact force, sensor frame: f_s − b_f − Rᵀ w
    fy = fy - state[1] - gy
    fz = fz - state[2] - gz
    cx, cy, cz = state[9], state[10], state[11]  # m_s − b_m − c × Rᵀ w
    mx = mx - state[3] - (cy * gz - cz * gy)
    my = my - state[4] - (cz * gx - cx * gz)
    mz = mz - state[5] - (cx * gy - cy * gx)
    px, py, pz = state[12], state[13], state[14]  # to the grasp point: m − p × f
    mx -= py * fz - pz * fy
    my -= pz * fx - px * fz
    mz -= px * fy - py * fx
    out[0] = r00 * fx + r01 * fy + r02 * fz  # to world coordinates
    out[1] = r10 * fx + r11 * fy + r12 * fz
    out[2] = r20 * fx + r21 * fy + r22 * fz
    out[3] = r00 * mx + r01 * my + r02 * mz
    out[4] = r10 * mx + r11 * my + r12 * mz
    out[5] = r20 * mx + r21 * my + r22 * mz
    omega_c = state[15]
    if omega_c >= 0.0:
        y = state[21:27]
        if state[20] == 0.0:
            state[20] = 1.0
            for k in range(6):
                y[k] = out[k]
        else:
            if dt != state[18]:  # the gain of this dt, kept while dt is unchanged
                state[19] = -math.expm1(-omega_c * dt)  # 1 − exp(−2π f_c dt)
                state[18] = dt
            a = state[19]
            for k in range(6):
                y[k] = y[k] + a * (out[k] - y[k])
                out[k] = y[k]
    if state[16] > 0.0:
        _shrink(out, 0, state[16])
    if state[17] > 0.0:
        _shrink(out, 3, state[17])


@numba.njit(cache=True, nogil=True)
def operator_tail(
    dt: float,
    direction: np.ndarray,
    v_d_m_s: float,
    tables: np.ndarray,
    project: bool,
    translation: np.ndarray,
    omega: np.ndarray,
    out: np.ndarray,
) -> None:
    """:meth:`pliant.control.operator.MechanismOperator.advance` after the direction: from the
    wrench ``out[0:6]`` and the unit ``direction`` (3,), the twist into ``out[6:12]`` (eq.
    1–4: :func:`admittance_step` on the state ``translation`` (6,), :func:`follower_step` on
    ``omega`` (3,)), the force across d into ``out[12:15]``, Δp into ``out[15:18]`` and the
    force along d into ``out[21]``. ``tables`` (5, 3, 3): K, D, M⁻¹ of the admittance, D_rot,
    M_rot⁻¹ of the force-follow."""
    wrench = out[0:6]
    twist = out[6:12]
    admittance_step(
        dt, wrench, direction, v_d_m_s, tables[0], tables[1], tables[2], project, translation, twist
    )
    follower_step(dt, wrench, tables[3], tables[4], omega, twist)
    out[21] = force_split(wrench, direction, out[12:15])
    out[15], out[16], out[17] = translation[0], translation[1], translation[2]


@numba.njit(cache=True, nogil=True)
def operator_step(
    dt: float,
    reading: np.ndarray,
    R: np.ndarray,
    v: np.ndarray,
    v_d_m_s: float,
    conditioning: np.ndarray,
    constants: np.ndarray,
    ring: np.ndarray,
    sums: np.ndarray,
    ints: np.ndarray,
    judged_ring: np.ndarray,
    judged_sums: np.ndarray,
    judged_ints: np.ndarray,
    estimate: np.ndarray,
    tables: np.ndarray,
    project: bool,
    translation: np.ndarray,
    omega: np.ndarray,
    out: np.ndarray,
) -> int:
    """The operator's tick from the raw reading with the paper's estimator, in one call:
    :func:`condition_step` into ``out[0:6]``, :func:`estimator_step` (ṗ_filt into
    ``out[18:21]``, the direction into ``estimate[3:6]``), :func:`operator_tail`; returns the
    estimator's bits. ``out`` (22,) as :func:`operator_tail`'s."""
    condition_step(dt, reading, R, conditioning, out)
    status = estimator_step(
        dt,
        v,
        out[0:3],
        constants,
        ring,
        sums,
        ints,
        judged_ring,
        judged_sums,
        judged_ints,
        estimate,
        out[18:21],
    )
    operator_tail(dt, estimate[3:6], v_d_m_s, tables, project, translation, omega, out)
    return status


@numba.njit(cache=True, nogil=True)
def joint_pd_step(
    dt: float,
    qdot_d: np.ndarray,
    q: np.ndarray,
    qdot: np.ndarray,
    tau_ff: np.ndarray,
    gains: np.ndarray,
    alpha: float,
    q_d: np.ndarray,
    qdot_filtered: np.ndarray,
    q_d_next: np.ndarray,
    qdot_filtered_next: np.ndarray,
    tau: np.ndarray,
) -> None:
    """:meth:`pliant.control.joint_pd.JointPD.step` into ``tau`` (n,) [N·m]: ``gains`` (4, n)
    P_j, D_j, −τ_max, τ_max; ``alpha`` the velocity low-pass gain (< 0: no filter, and
    ``qdot_filtered_next`` is not written); the reference ``q_d`` and the filter state
    ``qdot_filtered`` (n,) of the last step in, the next ones into ``q_d_next`` and
    ``qdot_filtered_next`` (n,)."""
    for i in range(q.shape[0]):
        v = qdot[i]
        if alpha >= 0.0:
            v = qdot_filtered[i] + (v - qdot_filtered[i]) * alpha
            qdot_filtered_next[i] = v
        reference = qdot_d[i] * dt + q_d[i]
        q_d_next[i] = reference
        # τ = D (q̇_d − q̇) + P (q_d − q) + τ_ff, then np.maximum / np.minimum (NaN kept)
        t = (qdot_d[i] - v) * gains[1, i] + (reference - q[i]) * gains[0, i] + tau_ff[i]
        if t < gains[2, i]:
            t = gains[2, i]
        if t > gains[3, i]:
            t = gains[3, i]
        tau[i] = t
