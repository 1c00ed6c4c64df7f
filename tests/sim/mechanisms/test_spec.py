"""Tests of pliant.sim.mechanisms.spec: Validation of the mechanism specs."""

from __future__ import annotations

import dataclasses

import mujoco
import pytest

from pliant.errors import ParameterError
from pliant.sim.mechanisms import (
    Latch,
    add_mechanism,
    cupboard_door,
    drawer,
)


def test_spec_validation() -> None:
    with pytest.raises(ParameterError, match="breakaway_force_n"):
        Latch(breakaway_force_n=-1.0)
    with pytest.raises(ParameterError, match="zone"):
        Latch(zone=0.0)
    with pytest.raises(ParameterError, match="friction_n"):
        dataclasses.replace(drawer(), friction_n=30.0)  # catch weaker than friction
    with pytest.raises(ParameterError, match="friction_nm"):
        dataclasses.replace(cupboard_door(), friction_nm=9.0)  # 20 N x 0.4 m = 8 N m
    with pytest.raises(ParameterError, match="leaf_axial_offset_m"):
        dataclasses.replace(cupboard_door(), leaf_axial_offset_m=0.5)
    with pytest.raises(ParameterError, match="carcass_size_m"):
        dataclasses.replace(drawer(), carcass_size_m=(0.5, 0.5, 0.03))
    with pytest.raises(ParameterError, match="name"):
        add_mechanism(mujoco.MjSpec(), drawer(), "a/b")
