"""Module-chain descriptions (``config/robots/*.yaml``) → :class:`RobotSpec`.

One YAML file describes a chain of joint modules from ``base_link`` outwards.
Per module (``modules[i]``): the joint (axis in the joint frame, origin in the
previous link's frame, output-side limits), the link it drives (mass, COM,
inertia about the COM in the link frame), the actuator (rotor inertia I_m,
gear ratio γ), the *true* friction of eq. (2) (motor side), the friction
estimate the controllers believe, and the module's sensors. Robot level:
gravity, the handle ``tool0`` and the home posture. ``docs/robots.md``
documents every key; :data:`MODULE_SCHEMA` and :data:`ROBOT_SCHEMA` are the
source of truth. Unknown keys and bad values raise
:class:`~mrm_common.errors.RobotDescriptionError` naming the key.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from mrm_common.errors import RobotDescriptionError
from mrm_common.schema import Field, Schema, validate

from mrm_description.friction import FrictionParams
from mrm_common.scenario import read_config_yaml
from mrm_description.urdf import spec_to_urdf

_XYZ: dict[str, Any] = dict(kind="floats", length=3, low=-10.0, high=10.0)

MODULE_SCHEMA: Schema = {
    "name": Field("str", default="", doc="free label of the module"),
    "joint": {
        "axis": Field("floats", length=3, low=-1.0, high=1.0, doc="unit rotation axis in the joint frame"),
        "origin": {
            "xyz": Field(**_XYZ, doc="joint frame position in the previous link's frame [m]"),
            "rpy": Field("floats", length=3, default=[0.0, 0.0, 0.0], low=-7.0, high=7.0,
                         doc="joint frame orientation (roll, pitch, yaw) in the previous link's frame [rad]"),
        },
        "limits": {
            "effort": Field("float", low=1e-6, high=1e4, doc="output-side torque limit [N·m]"),
            "velocity": Field("float", low=1e-6, high=1e3, doc="output-side velocity limit [rad/s]"),
            "lower": Field("float", low=-100.0, high=100.0, doc="lower position limit [rad]"),
            "upper": Field("float", low=-100.0, high=100.0, doc="upper position limit [rad]"),
        },
    },
    "link": {
        "mass": Field("float", low=1e-6, high=1e4, doc="link mass [kg]"),
        "com": Field(**_XYZ, doc="centre of mass in the link (= joint) frame [m]"),
        "inertia": Field("floats", length=6, low=-1e3, high=1e3,
                         doc="inertia about the COM, link-frame axes: ixx ixy ixz iyy iyz izz [kg·m²]"),
    },
    "actuator": {
        "rotor_inertia": Field("float", low=0.0, high=1.0, doc="I_m, rotor (+ gear input) inertia about its axis [kg·m²]"),
        "gear_ratio": Field("float", low=1.0, high=1e4, doc="γ, motor turns per joint turn"),
        "rotor_axis": Field("floats", length=3, low=-1.0, high=1.0, default=None, nullable=True,
                            doc="unit rotor axis in the joint frame; default: the joint axis (coaxial motor)"),
    },
    "friction": {
        "viscous": Field("float", low=0.0, high=10.0, doc="f_b, true viscous friction, motor side [N·m·s/rad]"),
        "coulomb": Field("float", low=0.0, high=10.0, doc="f_c, true Coulomb friction, motor side [N·m]"),
        "static": Field("float", low=0.0, high=10.0, doc="f_s, true static (breakaway − Coulomb), motor side [N·m]"),
        "stribeck": Field("float", low=0.0, high=1e4, doc="f_τ, true Stribeck exponent [s²/rad²]"),
        "ripple_amplitude": Field("float", default=0.0, low=0.0, high=10.0,
                                  doc="a_p, position-dependent Coulomb ripple, motor side [N·m] (≤ coulomb)"),
        "ripple_period": Field("float", default=2.0 * np.pi, low=1e-4, high=100.0,
                               doc="P_p, ripple period in joint angle [rad]"),
    },
    "friction_estimate": {
        "viscous": Field("float", default=0.012, low=0.0, high=10.0, doc="f̂_b [N·m·s/rad] (paper: 12 mN·m·s/rad)"),
        "coulomb": Field("float", default=0.030, low=0.0, high=10.0, doc="f̂_c [N·m] (paper: 30 mN·m)"),
        "static": Field("float", default=0.040, low=0.0, high=10.0, doc="f̂_s [N·m] (paper: 40 mN·m)"),
        "stribeck": Field("float", default=20.0, low=0.0, high=1e4, doc="f̂_τ [s²/rad²] (paper: 20)"),
    },
    "sensors": {
        "encoder_resolution": Field("float", default=2.0 * np.pi / 2**19, low=0.0, high=0.1,
                                    doc="output encoder quantum [rad] (0 = none)"),
        "velocity_cutoff_hz": Field("float", default=100.0, low=0.1, high=1e5,
                                    doc="first-order filter on the differenced encoder position [Hz]"),
        "torque_noise_std": Field("float", default=0.01, low=0.0, high=100.0, doc="τ_s noise std [N·m]"),
        "torque_delay_cycles": Field("int", default=1, low=0, high=100, doc="τ_s reading age [control periods]"),
    },
}

ROBOT_SCHEMA: Schema = {
    "name": Field("str", doc="robot name (URDF robot name)"),
    "description": Field("str", default=""),
    "gravity": Field("floats", length=3, default=[0.0, 0.0, -9.81], low=-100.0, high=100.0,
                     doc="gravity in base_link [m/s²]"),
    "home_q": Field("floats", doc="home joint positions [rad], one per module"),
    "handle": {
        "xyz": Field(**_XYZ, doc="tool0 position in the last link's frame [m]"),
        "rpy": Field("floats", length=3, default=[0.0, 0.0, 0.0], low=-7.0, high=7.0, doc="tool0 orientation [rad]"),
        "force_noise_std": Field("float", default=0.02, low=0.0, high=100.0, doc="handle force-sensor noise std per axis [N]"),
    },
    "modules": Field("any", doc="list of modules from the base outwards"),
    "can": Field("map", default={}, doc="the modules' CAN bus: protocol, EDS, drive scaling "
                 "(validated by mrm_hw_bridge.protocol.bus_description)"),
}


@dataclass(frozen=True)
class SensorSpec:
    """One module's sensors (see MODULE_SCHEMA["sensors"] for units)."""

    encoder_resolution: float
    velocity_cutoff_hz: float
    torque_noise_std: float
    torque_delay_cycles: int


@dataclass(frozen=True)
class ModuleSpec:
    """One joint module: the joint, the link it drives, actuator, friction and sensors.

    Vectors are numpy arrays; ``inertia`` is the 3×3 matrix about the COM [kg·m²].
    """

    name: str
    axis: np.ndarray
    origin_xyz: np.ndarray
    origin_rpy: np.ndarray
    effort_limit: float
    velocity_limit: float
    lower: float
    upper: float
    mass: float
    com: np.ndarray
    inertia: np.ndarray
    rotor_inertia: float
    gear_ratio: float
    rotor_axis: np.ndarray
    friction: FrictionParams
    friction_estimate: FrictionParams
    sensors: SensorSpec


@dataclass(frozen=True)
class RobotSpec:
    """A validated module chain.

    Attributes:
        name: robot name.
        modules: from the base outwards (module i drives joint_{i+1}, link_{i+1}).
        gravity: [m/s²] in base_link, shape (3,).
        home_q: [rad], shape (n,).
        handle_xyz, handle_rpy: tool0 in the last link's frame [m], [rad].
        force_noise_std: handle force-sensor noise std [N].
        source: the file it was read from (or None).
        description: free text.
    """

    name: str
    modules: tuple[ModuleSpec, ...]
    gravity: np.ndarray
    home_q: np.ndarray
    handle_xyz: np.ndarray
    handle_rpy: np.ndarray
    force_noise_std: float
    source: Path | None = None
    description: str = ""
    raw: dict[str, Any] = field(default_factory=dict, repr=False, compare=False)

    @property
    def n(self) -> int:
        return len(self.modules)

    @property
    def joint_names(self) -> list[str]:
        return [f"joint_{i + 1}" for i in range(self.n)]

    def _vec(self, attr: str) -> np.ndarray:
        return np.array([getattr(m, attr) for m in self.modules], dtype=float)

    @property
    def gear_ratios(self) -> np.ndarray:
        return self._vec("gear_ratio")

    @property
    def rotor_inertias(self) -> np.ndarray:
        return self._vec("rotor_inertia")

    @property
    def effort_limits(self) -> np.ndarray:
        """Output-side torque limits [N·m]."""
        return self._vec("effort_limit")

    @property
    def velocity_limits(self) -> np.ndarray:
        return self._vec("velocity_limit")

    @property
    def lower_limits(self) -> np.ndarray:
        return self._vec("lower")

    @property
    def upper_limits(self) -> np.ndarray:
        return self._vec("upper")

    def to_urdf(self) -> str:
        """The URDF (self-contained: rotor inertia, gear ratio and gravity in mrm tags)."""
        return spec_to_urdf(self)


def _inertia_matrix(v: list[float]) -> np.ndarray:
    ixx, ixy, ixz, iyy, iyz, izz = v
    return np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])


def _unit(key: str, v: list[float], err) -> np.ndarray:
    a = np.asarray(v, dtype=float)
    norm = float(np.linalg.norm(a))
    if abs(norm - 1.0) > 1e-6:
        raise err(key, f"must be a unit vector, got norm {norm:.6g}")
    return a / norm


def _module(i: int, data: Any, err) -> ModuleSpec:
    p = f"modules[{i}]."
    m = validate(data, MODULE_SCHEMA, p, err)
    j, lk, act, fr, fe, se = m["joint"], m["link"], m["actuator"], m["friction"], m["friction_estimate"], m["sensors"]
    axis = _unit(p + "joint.axis", j["axis"], err)
    rotor_axis = axis if act["rotor_axis"] is None else _unit(p + "actuator.rotor_axis", act["rotor_axis"], err)
    lim = j["limits"]
    if lim["lower"] >= lim["upper"]:
        raise err(p + "joint.limits.lower", f"must be below upper ({lim['upper']}), got {lim['lower']}")
    inertia = _inertia_matrix(lk["inertia"])
    eig = np.linalg.eigvalsh(inertia)
    if eig[0] <= 0.0:
        raise err(p + "link.inertia", f"must be positive definite, eigenvalues {eig.tolist()}")
    if eig[0] + eig[1] < eig[2] * (1.0 - 1e-9):
        raise err(p + "link.inertia", f"violates the triangle inequality (principal moments {eig.tolist()})")
    if fr["ripple_amplitude"] > fr["coulomb"]:
        raise err(p + "friction.ripple_amplitude",
                  f"must be <= coulomb ({fr['coulomb']}) so friction stays dissipative, got {fr['ripple_amplitude']}")
    return ModuleSpec(
        name=m["name"] or f"module_{i + 1}",
        axis=axis,
        origin_xyz=np.array(j["origin"]["xyz"]),
        origin_rpy=np.array(j["origin"]["rpy"]),
        effort_limit=lim["effort"], velocity_limit=lim["velocity"], lower=lim["lower"], upper=lim["upper"],
        mass=lk["mass"], com=np.array(lk["com"]), inertia=inertia,
        rotor_inertia=act["rotor_inertia"], gear_ratio=act["gear_ratio"], rotor_axis=rotor_axis,
        friction=FrictionParams(**fr),
        friction_estimate=FrictionParams(**fe),
        sensors=SensorSpec(**se),
    )


def robot_from_dict(data: Any, source: str | Path | None = None) -> RobotSpec:
    """Validate a module-chain mapping.

    Raises:
        RobotDescriptionError: naming the first unknown key or bad value.
    """
    src = str(source) if source else None

    def err(key: str, msg: str) -> RobotDescriptionError:
        return RobotDescriptionError(key, msg, src)

    r = validate(data, ROBOT_SCHEMA, "", err)
    mods = r["modules"]
    if not isinstance(mods, list) or not mods:
        raise err("modules", "must be a non-empty list of modules")
    if len(mods) > 64:
        raise err("modules", f"at most 64 modules, got {len(mods)}")
    modules = tuple(_module(i, m, err) for i, m in enumerate(mods))
    home = np.array(r["home_q"], dtype=float)
    if home.shape != (len(modules),):
        raise err("home_q", f"must have {len(modules)} elements (one per module), got {home.size}")
    for i, (qi, m) in enumerate(zip(home, modules)):
        if not m.lower <= qi <= m.upper:
            raise err(f"home_q[{i}]", f"must lie within [{m.lower}, {m.upper}], got {qi}")
    h = r["handle"]
    return RobotSpec(
        name=r["name"], modules=modules, gravity=np.array(r["gravity"]), home_q=home,
        handle_xyz=np.array(h["xyz"]), handle_rpy=np.array(h["rpy"]), force_noise_std=h["force_noise_std"],
        source=Path(source) if source else None, description=r["description"], raw=dict(data),
    )


def load_robot(path: str | Path) -> RobotSpec:
    """Read and validate ``config/robots/<name>.yaml`` (a path, or a name under config/robots).

    Raises:
        RobotDescriptionError: unreadable file, bad YAML, unknown key or bad value (key named).
    """
    data, p = read_config_yaml(path, "robots", "robot", RobotDescriptionError)
    return robot_from_dict(data, p.resolve())
