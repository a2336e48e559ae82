"""Scenario files (contract: "Scenarios and bags"), validated field by field.

A scenario fixes the robot (module chain), the human, the controller and its
parameters, the control rate, the duration and the seed. ``docs/scenarios.md``
documents every field; :data:`SCENARIO_SCHEMA` is the single source of truth.
Unknown keys and bad values raise :class:`~mrm_common.errors.ScenarioError`
naming the key.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from mrm_common.errors import ConfigError, ScenarioError
from mrm_common.schema import Field, Schema, validate

CONTROLLERS = ("fuzzy_nzsg", "actor_critic", "pd", "pd_comp")

SCENARIO_SCHEMA: Schema = {
    "name": Field("str", doc="scenario name, used in file names and reports"),
    "description": Field("str", default=""),
    "robot": Field("str", doc="module-chain YAML, relative to the scenario file or to config/"),
    "duration_s": Field("float", default=22.0, low=0.01, high=3600.0, doc="run length [s]"),
    "settle_s": Field("float", default=2.0, low=0.0, high=3600.0, doc="initial time excluded from metrics [s]"),
    "seed": Field("int", default=1, low=0, high=2**31 - 1),
    "initial_q": Field("floats", default=None, nullable=True, doc="initial joint positions [rad]; default: the robot's home"),
    "control": {
        "rate_hz": Field("float", default=1000.0, low=50.0, high=10000.0, doc="control rate [Hz]"),
        "substeps": Field("int", default=1, low=1, high=100, doc="plant integrator steps per control period"),
        "integrator": Field("str", default="imex", choices=("imex", "rk4"),
                            doc="plant integrator: RK4 linearly implicit in the friction (imex) or plain RK4"),
        "effort_limit_scale": Field("float", default=1.0, low=0.01, high=1.0, doc="fraction of each module's torque limit allowed"),
        "intention_lag_ticks": Field("int", default=None, nullable=True, low=0, high=1,
                                     doc="which tick's intention a player's command of tick k uses: 0 = q̂(k) (the "
                                         "estimator answers each sample before the players), 1 = q̂(k−1) (contract v3: "
                                         "the players never wait for the estimator; a period more in the force loop); "
                                         "default: 0 with the handle sensor, 1 with human.force_source estimated "
                                         "(docs/algorithm.md D11)"),
    },
    "human": {
        "damping": Field("floats", default=[20.0, 20.0, 20.0], low=0.0, high=1e4, length=3, doc="C_H diagonal [N·s/m]"),
        "stiffness": Field("floats", default=[300.0, 300.0, 300.0], low=0.0, high=1e5, length=3, doc="G_H diagonal [N/m]"),
        "force_bound_n": Field("float", default=2.6, low=0.01, high=1000.0, doc="b_f, assumed bound on the human force [N]"),
        "force_source": Field("str", default="measured", choices=("measured", "estimated"),
                              doc="handle force sensor, or f̂ from the joint torque sensors (published on wrench)"),
        "force_estimator": Field("str", default="momentum_observer", choices=("momentum_observer", "inverse_dynamics"),
                                 doc="with force_source estimated: link-side momentum observer or filtered inverse dynamics"),
        "force_observer": {
            "gain_times_period": Field("float", default=0.5, low=1e-3, high=5.0,
                                       doc="K·T of the momentum observer (K [1/s] = this × rate)"),
            "dead_band_n": Field("float", default=0.0, low=0.0, high=100.0,
                                 doc="soft dead band on |f̂| [N] (docs/algorithm.md E9: basis and cost)"),
            "calibration_samples": Field("int", default=0, low=0, high=100000,
                                         doc="start-up τ_s offset calibration [periods] (0 = off; robot at rest, no human)"),
            "jump_correction": Field("bool", default=True,
                                     doc="correct the midpoint balance for the τ_s jump at each command change "
                                         "(from the effort the bridge applied; docs/algorithm.md E9)"),
        },
        "handshake": {
            "centre": Field("floats", default=None, nullable=True, length=3, low=-5.0, high=5.0,
                            doc="centre of the hand's motion in base_link [m]; default: handle at initial_q"),
            "amplitude": Field("floats", default=[0.0, 0.03, 0.0], length=3, low=-1.0, high=1.0,
                               doc="amplitude per axis of base_link [m]"),
            "frequency_hz": Field("float", default=1.0, low=0.0, high=5.0, doc="handshake frequency [Hz]"),
            "frequency_variation": Field("float", default=0.1, low=0.0, high=0.9, doc="± fraction, seeded, per cycle"),
            "amplitude_variation": Field("float", default=0.2, low=0.0, high=0.9, doc="± fraction, seeded, per cycle"),
            "ramp_s": Field("float", default=1.0, low=0.0, high=60.0, doc="amplitude ramp-in time [s]"),
        },
    },
    "controller": {
        "name": Field("str", default="fuzzy_nzsg", choices=CONTROLLERS),
        "params": Field("map", default={}, doc="controller parameters; validated by the controller"),
        "weights_file": Field("str", default=None, nullable=True, doc="critic weights to start from (.npz)"),
        "model": Field("str", default="nominal", choices=("nominal", "true"),
                       doc="controllers' model: the robot file (nominal) or the true plant incl. plant.mismatch "
                           "(an evaluation oracle: the reference a mismatch is measured against)"),
    },
    "estimator": {
        "params": Field("map", default={}, doc="intention-estimator parameters; validated by the estimator"),
    },
    "plant": {
        "friction_scale": Field("floats", default=None, nullable=True, low=0.0, high=10.0,
                                doc="multiply each module's true friction (per joint)"),
        "friction_estimate_error": Field("float", default=0.0, low=-0.9, high=5.0,
                                         doc="controllers' friction estimates = the robot's nominal estimate × (1 + this); f̂_τ unchanged"),
        "dbc_quantisation": Field("bool", default=False, doc="quantise all signals as the CAN DBC does"),
        "sensor_noise": Field("bool", default=True, doc="sensor noise and delay on"),
        # the TRUE plant differs from the controllers' model (robot file); lists: 1 value (all joints) or n
        "mismatch": {
            "payload_kg": Field("float", default=0.0, low=0.0, high=100.0,
                                doc="point mass at the handle tool0 (true plant only) [kg]"),
            "link_mass_scale": Field("floats", default=None, nullable=True, low=0.01, high=100.0,
                                     doc="true link mass and inertia = robot file × this (per joint)"),
            "rotor_inertia_scale": Field("floats", default=None, nullable=True, low=0.01, high=100.0,
                                         doc="true rotor inertia I_m = robot file × this (per joint)"),
            "friction_viscous_scale": Field("floats", default=None, nullable=True, low=0.0, high=10.0,
                                            doc="true f_b × this (per joint, on top of friction_scale)"),
            "friction_coulomb_scale": Field("floats", default=None, nullable=True, low=0.0, high=10.0,
                                            doc="true f_c (and ripple) × this (per joint, on top of friction_scale)"),
            "friction_static_scale": Field("floats", default=None, nullable=True, low=0.0, high=10.0,
                                           doc="true f_s × this (per joint, on top of friction_scale)"),
            "friction_stribeck_scale": Field("floats", default=None, nullable=True, low=0.01, high=100.0,
                                             doc="true Stribeck exponent f_τ × this (per joint)"),
            "torque_sensor_gain": Field("floats", default=None, nullable=True, low=0.1, high=10.0,
                                        doc="τ_s reading = gain × τ_s + offset (per joint; default 1)"),
            "torque_sensor_offset_nm": Field("floats", default=None, nullable=True, low=-100.0, high=100.0,
                                             doc="τ_s reading offset [N·m] (per joint; default 0)"),
            "torque_sensor_delay_cycles": Field("floats", default=None, nullable=True, low=0.0, high=100.0,
                                                doc="τ_s reading age [control periods] (integers, per joint; default: robot file)"),
        },
    },
}


@dataclass(frozen=True)
class Scenario:
    """A validated scenario.

    Attributes:
        data: the validated mapping, defaults filled in (same shape as the file).
        path: the file it was read from, or None.
        robot_path: the module-chain YAML resolved to an absolute path.
    """

    data: dict[str, Any]
    path: Path | None
    robot_path: Path

    def __getitem__(self, key: str) -> Any:
        return self.data[key]

    @property
    def name(self) -> str:
        return self.data["name"]

    @property
    def rate_hz(self) -> float:
        return self.data["control"]["rate_hz"]

    @property
    def period_s(self) -> float:
        return 1.0 / self.data["control"]["rate_hz"]

    @property
    def intention_lag_ticks(self) -> int:
        """0: a player's command of tick k uses q̂(k); 1: q̂(k−1) (``control.intention_lag_ticks``; unset: 1
        with an estimated force, whose noise the same-tick q̂ passes straight on, else 0; docs/algorithm.md D11)."""
        lag = self.data["control"]["intention_lag_ticks"]
        if lag is None:
            return 1 if self.data["human"]["force_source"] == "estimated" else 0
        return int(lag)

    @property
    def n_cycles(self) -> int:
        return int(round(self.data["duration_s"] * self.rate_hz))

    def to_yaml(self) -> str:
        return yaml.safe_dump(self.data, sort_keys=False)


CONFIG_PACKAGE = "mrm_common"
"""The package whose share folder holds the installed ``config/`` tree (``share/mrm_common/config``)."""


def package_share_dir(package: str) -> Path | None:
    """``share/<package>`` of an installed (colcon) package, found through the ament index, or None
    (no ``ament_index_python``, or the package is not on ``AMENT_PREFIX_PATH``)."""
    try:
        from ament_index_python.packages import PackageNotFoundError, get_package_share_directory
    except ImportError:  # deliberate: the ament index is optional (the repository layout runs without ROS)
        return None
    try:
        return Path(get_package_share_directory(package))
    except (PackageNotFoundError, ValueError, LookupError):
        return None


def installed_config_dir() -> Path | None:
    """``share/mrm_common/config`` of a colcon install, found through the ament index (or None)."""
    share = package_share_dir(CONFIG_PACKAGE)
    if share is None:
        return None
    d = share / "config"
    return d if (d / "robots").is_dir() else None


def config_dir() -> Path:
    """The mrm ``config/`` folder (robots, scenarios, params, CAN DBC, the DDS profile).

    Order: ``$MRM_CONFIG_DIR``; the source checkout this module lives in (the repository
    layout, editable installs, no build needed); the installed ``share/mrm_common/config``
    found through the ament index (a colcon install, any working directory); the working
    directory and its parents.
    """
    import os

    env = os.environ.get("MRM_CONFIG_DIR")
    if env:
        return Path(env)
    checkout = Path(__file__).resolve().parents[3] / "config"  # <repo>/src/mrm_common/mrm_common/scenario.py
    if (checkout / "robots").is_dir():
        return checkout
    installed = installed_config_dir()
    if installed is not None:
        return installed
    for parent in (Path.cwd().resolve() / "_").parents:
        if (parent / "config" / "robots").is_dir():
            return parent / "config"
    raise ScenarioError("", "cannot find the mrm config/ folder (robots, scenarios): run from the repository, "
                            "source a colcon install (share/mrm_common/config) or set MRM_CONFIG_DIR=/path/to/config")


def resolve_config_path(name: str, relative_to: Path | None, sub: str) -> Path:
    """Resolve a config reference: absolute, relative to a file, or under ``config/<sub>``."""
    p = Path(name)
    candidates = [p] if p.is_absolute() else []
    if relative_to is not None:
        candidates.append(relative_to.parent / p)
    candidates += [config_dir() / sub / p, config_dir() / p]
    for c in candidates:
        # A scenario naming "chain3.yaml" means the robot, never the scenario file itself.
        if c.is_file() and (relative_to is None or c.resolve() != relative_to.resolve()):
            return c.resolve()
    raise ScenarioError(sub.rstrip("s"), f"file {name!r} not found (looked in {', '.join(str(c.parent) for c in candidates)})")


def read_config_yaml(path: str | Path, sub: str, what: str, error: type[ConfigError]) -> tuple[Any, Path]:
    """(YAML content, file) of ``path``, or of ``config/<sub>/<path>`` (``.yaml`` optional) if ``path``
    is no file. Raises ``error`` (``what`` names the kind of file) if none exists or the YAML is bad."""
    p = Path(path)
    if not p.is_file():
        for cand in (config_dir() / sub / p, config_dir() / sub / f"{p}.yaml"):
            if cand.is_file():
                p = cand
                break
        else:
            raise error("", f"{what} file {str(path)!r} not found")
    try:
        return yaml.safe_load(p.read_text()), p
    except yaml.YAMLError as exc:
        raise error("", f"not valid YAML: {exc}", str(p)) from exc


def apply_overrides(data: dict[str, Any], overrides: dict[str, Any]) -> dict[str, Any]:
    """Return a copy of ``data`` with dotted-key overrides applied (``controller.name: pd``)."""
    out = copy.deepcopy(data)
    for dotted, value in overrides.items():
        if value is None:
            continue
        node = out
        parts = dotted.split(".")
        for part in parts[:-1]:
            node = node.setdefault(part, {})
        node[parts[-1]] = value
    return out


def scenario_from_dict(data: Any, path: Path | None = None, overrides: dict[str, Any] | None = None) -> Scenario:
    """Validate a scenario mapping (and optional dotted overrides)."""
    if overrides:
        data = apply_overrides(data or {}, overrides)
    src = str(path) if path else None

    def err(key: str, msg: str) -> ScenarioError:
        return ScenarioError(key, msg, src)

    valid = validate(data, SCENARIO_SCHEMA, err=err)
    if valid["settle_s"] >= valid["duration_s"]:
        raise err("settle_s", f"must be shorter than duration_s ({valid['duration_s']} s)")
    robot_path = resolve_config_path(valid["robot"], path, "robots")
    return Scenario(valid, path, robot_path)


def load_scenario(path: str | Path, overrides: dict[str, Any] | None = None) -> Scenario:
    """Read and validate a scenario file.

    Args:
        path: a YAML file, or a name under ``config/scenarios/`` (``nominal`` or ``nominal.yaml``).
        overrides: dotted keys to replace, e.g. ``{"controller.name": "pd", "seed": 3}``.

    Raises:
        ScenarioError: unreadable file, bad YAML, unknown key or bad value (the key is named).
    """
    data, p = read_config_yaml(path, "scenarios", "scenario", ScenarioError)
    return scenario_from_dict(data, p.resolve(), overrides)
