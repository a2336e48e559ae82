"""Model mismatch: the TRUE plant of a scenario (``plant.mismatch``) versus the controllers' model.

The robot file describes the modules as the controllers know them (their model); a scenario's
``plant.mismatch`` makes the emulated plant differ from it:

* ``payload_kg``: a point mass at the handle tool0, lumped into the last link (mass, COM,
  inertia about the new COM by the parallel-axis theorem);
* ``link_mass_scale``: each link's mass and inertia × s (COM kept);
* ``rotor_inertia_scale``: each I_m × s;
* ``friction_{viscous,coulomb,static,stribeck}_scale``: each true friction parameter of eq. (2)
  × s (coulomb also scales the ripple so it stays ≤ coulomb), on top of ``plant.friction_scale``;
* ``torque_sensor_gain`` / ``torque_sensor_offset_nm``: τ_s reading = gain·τ_s + offset;
* ``torque_sensor_delay_cycles``: the τ_s reading age.

Lists hold one value (every joint) or one per joint. :func:`true_spec` gives the plant's spec,
:func:`torque_sensor_calibration` the sensor gain and offset; ``controller.model: true`` builds the
controllers from the same (an oracle reference, see ``mrm_control.factory``).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from mrm_common.errors import ScenarioError
from mrm_description.friction import FrictionParams
from mrm_description.robot_spec import ModuleSpec, RobotSpec

__all__ = ["per_joint", "true_spec", "torque_sensor_calibration", "true_friction"]


def per_joint(values, n: int, key: str, default: float) -> np.ndarray:
    """A scenario list of 1 or n values (or None → ``default``) as an (n,) array.

    Raises:
        ScenarioError: naming ``key`` if the length is neither 1 nor n.
    """
    if values is None:
        return np.full(n, float(default))
    v = np.asarray(values, dtype=float)
    if v.size == 1:
        return np.full(n, float(v[0]))
    if v.shape != (n,):
        raise ScenarioError(key, f"must have 1 or {n} elements, got {v.size}")
    return v


def _with_payload(m: ModuleSpec, mass: float, at: np.ndarray) -> ModuleSpec:
    """Module ``m`` with a point mass ``mass`` [kg] at ``at`` (link frame) lumped into its link."""
    total = m.mass + mass
    com = (m.mass * m.com + mass * at) / total
    eye = np.eye(3)
    d1, d2 = m.com - com, at - com
    inertia = (m.inertia + m.mass * (d1 @ d1 * eye - np.outer(d1, d1))
               + mass * (d2 @ d2 * eye - np.outer(d2, d2)))
    return dataclasses.replace(m, mass=total, com=com, inertia=inertia)


def true_friction(spec: RobotSpec, plant: dict) -> list[FrictionParams]:
    """The plant's true friction per joint: the robot file × ``friction_scale`` × the per-parameter mismatch."""
    n = spec.n
    mm = plant.get("mismatch") or {}
    fs = per_joint(plant.get("friction_scale"), n, "plant.friction_scale", 1.0)
    sb = per_joint(mm.get("friction_viscous_scale"), n, "plant.mismatch.friction_viscous_scale", 1.0)
    sc = per_joint(mm.get("friction_coulomb_scale"), n, "plant.mismatch.friction_coulomb_scale", 1.0)
    ss = per_joint(mm.get("friction_static_scale"), n, "plant.mismatch.friction_static_scale", 1.0)
    st = per_joint(mm.get("friction_stribeck_scale"), n, "plant.mismatch.friction_stribeck_scale", 1.0)
    out = []
    for i, m in enumerate(spec.modules):
        f = m.friction.scaled(fs[i])
        out.append(FrictionParams(f.viscous * sb[i], f.coulomb * sc[i], f.static * ss[i], f.stribeck * st[i],
                                  f.ripple_amplitude * sc[i], f.ripple_period))
    return out


def true_spec(spec: RobotSpec, plant: dict) -> RobotSpec:
    """The spec of the true plant: ``spec`` with ``plant.mismatch`` applied (friction per parameter
    included; ``plant.friction_scale`` is NOT applied here — the plant applies it itself).

    Args:
        spec: the robot file's spec (the controllers' model).
        plant: the validated scenario ``plant`` section.

    Raises:
        ScenarioError: a per-joint list of the wrong length (the key is named).
    """
    n = spec.n
    mm = plant.get("mismatch") or {}
    lm = per_joint(mm.get("link_mass_scale"), n, "plant.mismatch.link_mass_scale", 1.0)
    ri = per_joint(mm.get("rotor_inertia_scale"), n, "plant.mismatch.rotor_inertia_scale", 1.0)
    delay = mm.get("torque_sensor_delay_cycles")
    dl = None if delay is None else per_joint(delay, n, "plant.mismatch.torque_sensor_delay_cycles", 0.0)
    if dl is not None and np.any(dl != np.round(dl)):
        raise ScenarioError("plant.mismatch.torque_sensor_delay_cycles", f"must be whole periods, got {dl.tolist()}")
    no_scale = {**plant, "friction_scale": None}
    fr = true_friction(spec, no_scale)
    mods = []
    for i, m in enumerate(spec.modules):
        m = dataclasses.replace(m, mass=m.mass * lm[i], inertia=m.inertia * lm[i],
                                rotor_inertia=m.rotor_inertia * ri[i], friction=fr[i])
        if dl is not None:
            m = dataclasses.replace(m, sensors=dataclasses.replace(m.sensors, torque_delay_cycles=int(dl[i])))
        mods.append(m)
    payload = float(mm.get("payload_kg") or 0.0)
    if payload > 0.0:
        mods[-1] = _with_payload(mods[-1], payload, np.asarray(spec.handle_xyz, dtype=float))
    return dataclasses.replace(spec, modules=tuple(mods))


def torque_sensor_calibration(n: int, plant: dict) -> tuple[np.ndarray, np.ndarray]:
    """(gain, offset [N·m]) of each joint's torque sensor under ``plant.mismatch`` (default 1, 0)."""
    mm = plant.get("mismatch") or {}
    return (per_joint(mm.get("torque_sensor_gain"), n, "plant.mismatch.torque_sensor_gain", 1.0),
            per_joint(mm.get("torque_sensor_offset_nm"), n, "plant.mismatch.torque_sensor_offset_nm", 0.0))
