"""A :class:`~mrm_sim.plant.Plant` from a validated scenario (``make_plant``)."""

from __future__ import annotations

import numpy as np

from mrm_common.errors import ScenarioError
from mrm_sim.human import HandshakeIntention, HumanLimb
from mrm_description.mismatch import torque_sensor_calibration, true_spec
from mrm_description.model import RobotModel
from mrm_sim.plant import Plant
from mrm_description.robot_spec import load_robot


def make_plant(scenario, seed: int | None = None, integrator: str | None = None) -> Plant:
    """The plant a scenario describes (robot, human, sensors, friction options, seed).

    The handshake centre defaults to the handle position at the initial posture.
    The human's per-cycle variation and the sensor noise are seeded from ``seed``
    (default: the scenario's ``seed``) through independent streams. ``integrator``
    overrides the plant's default integrator (``"rk4"`` or ``"imex"``; benchmarks, studies).
    ``plant.mismatch`` makes the plant differ from the robot file (:mod:`mrm_description.mismatch`).

    Raises:
        ScenarioError: ``initial_q`` or ``plant.friction_scale`` of the wrong length.
    """
    pl = scenario["plant"]
    spec = true_spec(load_robot(scenario.robot_path), pl)   # plant.mismatch: the true plant ≠ the robot file
    tau_gain, tau_offset = torque_sensor_calibration(spec.n, pl)
    seed = int(scenario["seed"] if seed is None else seed)
    n = spec.n
    q0 = scenario["initial_q"]
    if q0 is not None and len(q0) != n:
        raise ScenarioError("initial_q", f"must have {n} elements for robot {spec.name!r}, got {len(q0)}")
    fs = pl["friction_scale"]
    if fs is not None:
        if len(fs) == 1:
            fs = list(fs) * n
        if len(fs) != n:
            raise ScenarioError("plant.friction_scale", f"must have 1 or {n} elements, got {len(fs)}")
    q_init = spec.home_q if q0 is None else np.asarray(q0, dtype=float)
    hs = scenario["human"]["handshake"]
    human_ss, sensor_ss = np.random.SeedSequence(seed).spawn(2)
    model = RobotModel(spec)
    centre = model.handle_position(q_init) if hs["centre"] is None else hs["centre"]
    intention = HandshakeIntention(centre, hs["amplitude"], hs["frequency_hz"], hs["frequency_variation"],
                                   hs["amplitude_variation"], hs["ramp_s"], rng=np.random.default_rng(human_ss))
    human = HumanLimb(scenario["human"]["damping"], scenario["human"]["stiffness"], intention)
    ctl = scenario["control"]
    return Plant(spec, rate_hz=ctl["rate_hz"], substeps=ctl["substeps"], human=human, friction=True,
                 friction_scale=fs, friction_estimate_error=pl["friction_estimate_error"],
                 sensor_noise=pl["sensor_noise"], dbc_quantisation=pl["dbc_quantisation"],
                 effort_limit_scale=ctl["effort_limit_scale"], seed=int(sensor_ss.generate_state(1)[0]),
                 initial_q=q_init, integrator=integrator or ctl["integrator"], torque_sensor_gain=tau_gain,
                 torque_sensor_offset=tau_offset)
