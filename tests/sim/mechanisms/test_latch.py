"""Tests of pliant.sim.mechanisms.latch.

LatchController: the break-away latch holds below its force and releases above.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import mujoco
import pytest

from pliant.sim.mechanisms import (
    Latch,
    LatchController,
    Mechanism,
    cupboard_door,
    drawer,
    microwave_door,
)
from tests.sim.mechanisms.helpers import (
    build,
    push_at_handle,
)


@pytest.mark.parametrize("make", [drawer, cupboard_door, microwave_door])
def test_latch_holds_below_and_releases_above_breakaway(make: Callable[[], Mechanism]) -> None:
    mech = make()
    zone = mech.latch.zone
    below = push_at_handle(mech, 0.8)
    assert below.max() < 0.2 * zone, below.max()
    above = push_at_handle(mech, 1.2)
    assert above.max() > zone


def test_latch_controller_switches_friction() -> None:
    mech = cupboard_door()
    model, data, names = build(mech)
    latch = LatchController(model, mech, names)
    dof = model.joint(names.joint).dofadr[0]
    assert model.dof_frictionloss[dof] == pytest.approx(20.0 * 0.40)  # compiled latched
    assert latch.update(model, data)
    data.qpos[0] = 0.05
    assert not latch.update(model, data)
    assert model.dof_frictionloss[dof] == pytest.approx(0.2)
    assert latch.frictionloss(0.0) == pytest.approx(8.0)
    # The hold fades across the zone (0.03 rad) like a magnet's pull, down to the friction.
    assert latch.frictionloss(0.015) == pytest.approx(4.0)
    assert latch.frictionloss(0.0299) == pytest.approx(0.2)


def test_no_latch_means_plain_friction() -> None:
    mech = dataclasses.replace(drawer(), latch=Latch())
    model, _, names = build(mech)
    latch = LatchController(model, mech, names)
    assert latch.frictionloss(0.0) == latch.frictionloss(0.2) == pytest.approx(2.0)
    assert not latch.update(model, mujoco.MjData(model))
