"""Constrained one-DoF mechanisms for the MuJoCo world: drawers, doors, lids (paper Sec. III-C).

The paper's robot opens a drawer, a cupboard door and a microwave door; the doors (and the drawer
of Fig. 6/7) need a break-away force of 20 N and 15 N "before they start moving without any
noteworthy resistance". This package describes such devices and any other sliding or hinged
one-DoF device, one concern per module:

- :mod:`~pliant.sim.mechanisms.spec` -- validated specs (:class:`Prismatic`, :class:`Revolute`,
  with a :class:`Latch`); plain data, no MuJoCo;
- :mod:`~pliant.sim.mechanisms.presets` -- the paper's devices and a kitchen front;
- :mod:`~pliant.sim.mechanisms.schema` -- the TOML schema (load, and describe back);
- :mod:`~pliant.sim.mechanisms.builder` -- the spec into an ``mujoco.MjSpec``;
- :mod:`~pliant.sim.mechanisms.latch` -- the break-away latch at run time;
- :mod:`~pliant.sim.mechanisms.state` -- the ground truth an evaluation needs (the state and
  the articulation).

World convention: z up; the robot stands near the origin facing +x; device fronts face -x at about
x = 0.8 m. The joint coordinate q is the opening from closed (q = 0 closed, q > 0 open), in metres
for a drawer and radians for a door. See ``docs/mechanisms.md`` for frames, the TOML schema and
the latch model.
"""

from pliant.sim.mechanisms.builder import (
    ARMATURE,
    FURNITURE_CONAFFINITY,
    FURNITURE_CONTYPE,
    MechanismNames,
    add_mechanism,
)
from pliant.sim.mechanisms.latch import LatchController
from pliant.sim.mechanisms.presets import (
    KITCHEN,
    PRESETS,
    cupboard_door,
    drawer,
    kitchen,
    microwave_door,
    translated,
)
from pliant.sim.mechanisms.schema import describe_mechanism, load_mechanism, mechanism_from_dict
from pliant.sim.mechanisms.spec import PANEL_M, Latch, Mechanism, Prismatic, Revolute, goal
from pliant.sim.mechanisms.state import (
    ArticulationTruth,
    MechanismGauge,
    MechanismState,
    articulation_truth,
    mechanism_state,
    start_force_n,
)

__all__ = [
    "ARMATURE",
    "FURNITURE_CONAFFINITY",
    "FURNITURE_CONTYPE",
    "KITCHEN",
    "PANEL_M",
    "PRESETS",
    "ArticulationTruth",
    "Latch",
    "LatchController",
    "Mechanism",
    "MechanismGauge",
    "MechanismNames",
    "MechanismState",
    "Prismatic",
    "Revolute",
    "add_mechanism",
    "articulation_truth",
    "cupboard_door",
    "describe_mechanism",
    "drawer",
    "goal",
    "kitchen",
    "load_mechanism",
    "mechanism_from_dict",
    "mechanism_state",
    "microwave_door",
    "start_force_n",
    "translated",
]
