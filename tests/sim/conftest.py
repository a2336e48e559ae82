"""Helpers for the mrm_sim tests: robot variants built from the shipped YAML."""

from __future__ import annotations

import copy
from collections.abc import Callable

import pytest
import yaml

from mrm_common.scenario import config_dir
from mrm_sim.robot_spec import RobotSpec, robot_from_dict


def robot_dict(name: str) -> dict:
    """The raw mapping of config/robots/<name>.yaml (a fresh copy)."""
    return copy.deepcopy(yaml.safe_load((config_dir() / "robots" / f"{name}.yaml").read_text()))


@pytest.fixture
def variant() -> Callable[..., RobotSpec]:
    """variant(name, edit) -> RobotSpec: the shipped robot after ``edit(raw_dict)`` mutates it."""

    def make(name: str, edit: Callable[[dict], None] | None = None) -> RobotSpec:
        d = robot_dict(name)
        if edit is not None:
            edit(d)
        return robot_from_dict(d)

    return make
