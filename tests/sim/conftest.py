"""Helpers for the mrm_sim tests: robot variants built from the shipped YAML."""

from __future__ import annotations

from collections.abc import Callable

import pytest
from sim_helpers import robot_dict

from mrm_sim.robot_spec import RobotSpec, robot_from_dict


@pytest.fixture
def variant() -> Callable[..., RobotSpec]:
    """variant(name, edit) -> RobotSpec: the shipped robot after ``edit(raw_dict)`` mutates it."""

    def make(name: str, edit: Callable[[dict], None] | None = None) -> RobotSpec:
        d = robot_dict(name)
        if edit is not None:
            edit(d)
        return robot_from_dict(d)

    return make
