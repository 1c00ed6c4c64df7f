"""The break-away latch at run time: position-dependent Coulomb friction of the joint."""

from __future__ import annotations

import mujoco

from pliant.sim.mechanisms.builder import MechanismNames
from pliant.sim.mechanisms.spec import Mechanism, free_friction, latched_friction


class LatchController:
    """Break-away latch as position-dependent Coulomb friction of the mechanism's joint.

    At closed the joint's ``dof_frictionloss`` is the hold force (``breakaway_force_n`` [N] for a
    slide, ``breakaway_force_n · handle_radius_m`` [N m] for a hinge); it fades linearly to the
    normal friction at ``latch.zone`` and stays there beyond. MuJoCo's dry friction is a
    constraint whose force is bounded by ``frictionloss``, so the mechanism holds below the
    break-away force and moves above it, with a clean threshold. Call :meth:`update` before
    every ``mj_step``. It writes the model: datas sharing one model share the latch state.
    """

    def __init__(self, model: mujoco.MjModel, mech: Mechanism, names: MechanismNames) -> None:
        joint = model.joint(names.joint)
        self._dof = int(joint.dofadr[0])
        self._qpos = int(joint.qposadr[0])
        self._zone = mech.latch.zone
        self._held = latched_friction(mech)
        self._free = free_friction(mech)
        self._latched = mech.latch.breakaway_force_n > 0.0

    def frictionloss(self, q: float) -> float:
        """Dry friction [N] or [N m] of the joint at opening q [m] or [rad].

        The hold force is full at closed and fades linearly to the normal friction across the
        zone, like a magnet whose pull drops with the gap: once the break-away force is
        exceeded the mechanism snaps free instead of dragging the full force along the zone.
        """
        if q <= 0.0:
            return self._held
        return max(self._free, self._held * (1.0 - q / self._zone))

    def update(self, model: mujoco.MjModel, data: mujoco.MjData) -> bool:
        """Set the joint's frictionloss for the current q; True while a latch holds."""
        q = float(data.qpos[self._qpos])
        model.dof_frictionloss[self._dof] = self.frictionloss(q)
        return self._latched and q <= self._zone
