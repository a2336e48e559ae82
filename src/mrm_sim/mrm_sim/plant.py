"""The emulated robot + human plant (ROS-free), integrated in lockstep with the controllers.

API::

    plant = make_plant(scenario, seed=None)     # Scenario → Plant (robot, human, sensors, seed)
    plant = Plant(spec, rate_hz=1000.0, substeps=2, human=HumanLimb(...) | None,
                  friction=True, sensor_noise=True, seed=0, ...)   # direct construction
    plant.reset(q0=None, dq0=None)              # at q0 (default: initial q), at rest, t = 0, command 0
    js, wrench = plant.measure(stamp_ns)        # JointStateSample (q, q̇, τ_s measured), WrenchSample
                                                # (handle force, base_link): sensors applied at t_k
    plant.step(effort_command)                  # (n,) joint-output torque γ·u [N·m], clamped to the
                                                # limits, held over [t_k, t_k + T); advances t by T
    plant.truth                                 # PlantTruth at t (t, q, dq, ddq, tau_s, u_motor, effort,
                                                # friction_motor, f, z, dz, z_hd)
    plant.friction_estimate(i)                  # FrictionParams the controllers believe for joint_i (1-based)
    plant.friction_true(i), plant.energy(), plant.model (RobotModel), plant.spec, plant.period_s, plant.t

Cycle: ``measure`` once per tick (it advances the velocity filter and the τ_s delay
line; a repeated call at the same tick returns the same samples), then ``step``.
``truth`` after ``step`` is the state at t_{k+1}; its τ_s, q̈ and f are the values at
t_{k+1}⁻ (under the command just applied), which is what ``measure`` samples next.

Integrator: classical RK4 with ``substeps`` steps per control period (h = T/substeps),
the command held (zero-order hold) and the human's z_Hd evaluated exactly at the
stage times. RK4 conserves energy far below 1e-6 over 10 s at h = 0.5 ms with friction
and input off (tests/sim/test_plant.py), and with friction on the sign is regularised
(``tanh(q̇/w)``) with w chosen so the friction slope stays inside RK4's stability
region (see ``mrm_sim.friction`` and docs/robots.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from mrm_common import can_scaling
from mrm_common.errors import DivergenceError, ModelError
from mrm_common.signals import JointStateSample, WrenchSample
from mrm_sim.friction import FrictionModel, FrictionParams
from mrm_sim.human import HumanLimb
from mrm_sim.model import RobotModel
from mrm_sim.robot_spec import RobotSpec
from mrm_sim.sensors import ForceSensor, JointSensors, quantise_array

SIGN_WIDTH_MIN = 1e-3      # rad/s, floor of the friction sign regularisation
SIGN_STABILITY_GAIN = 1.5  # λ_max·h kept ≤ this (RK4 real-axis limit 2.78)
_TABLE_PERIODS = 1000      # z_Hd table length [control periods]
_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


@dataclass(frozen=True)
class PlantTruth:
    """Ground truth at time t (evaluation only; controllers never read it).

    Attributes:
        t: time [s]. q [rad], dq [rad/s], ddq [rad/s²]: joint state, (n,).
        tau_s: true link-side joint torque [N·m], (n,).
        u_motor: motor torque applied [N·m] (motor side), (n,).
        effort: γ·u applied (after clamping) [N·m], (n,).
        friction_motor: true friction torque [N·m] (motor side), (n,).
        f: force the human exerts on the handle [N], base_link, (3,).
        z, dz: handle position [m] and velocity [m/s], (3,).
        z_hd: the human's intended handle position (ground truth) [m], (3,); = z without a human.

    The arrays are not changed afterwards (each period makes new ones), so keeping a truth is safe.
    """

    t: float
    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    tau_s: np.ndarray
    u_motor: np.ndarray
    effort: np.ndarray
    friction_motor: np.ndarray
    f: np.ndarray
    z: np.ndarray
    dz: np.ndarray
    z_hd: np.ndarray


def _solve(M: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Solve the SPD system M x = b (closed form for n ≤ 2, LAPACK otherwise)."""
    n = b.shape[0]
    if n == 2:
        (a, c), (_, d) = M.tolist()
        b0, b1 = b.tolist()
        det = a * d - c * c
        return np.array([(d * b0 - c * b1) / det, (a * b1 - c * b0) / det])
    if n == 1:
        return b / M[0, 0]
    return np.linalg.solve(M, b)


class Plant:
    """Robot (links + rotors, friction, sensors) and human, stepped once per control period.

    Args:
        spec: the module chain.
        rate_hz: control rate [Hz]; substeps: RK4 steps per period.
        human: the human limb (None = no human force).
        friction: False = frictionless (energy test).
        friction_scale: multiply each joint's true friction, (n,) or None.
        friction_estimate_error: controllers' estimate = nominal estimate × (1 + this).
        sensor_noise: False = no sensor noise and no τ_s delay.
        dbc_quantisation: quantise measured signals and the effort command to the CAN DBC resolutions.
        effort_limit_scale: fraction of each torque limit allowed.
        seed: seeds the sensor noise (and nothing else; the human brings its own).
        initial_q: default reset posture [rad] (None = the robot's home).
        friction_sign_width: override the sign regularisation width w [rad/s] (all joints).
    """

    def __init__(self, spec: RobotSpec, rate_hz: float = 1000.0, substeps: int = 2, human: HumanLimb | None = None,
                 friction: bool = True, friction_scale=None, friction_estimate_error: float = 0.0,
                 sensor_noise: bool = True, dbc_quantisation: bool = False, effort_limit_scale: float = 1.0,
                 seed: int = 0, initial_q=None, friction_sign_width: float | None = None) -> None:
        if not (rate_hz > 0.0 and math.isfinite(rate_hz)) or int(substeps) < 1:
            raise ModelError(f"rate_hz must be > 0 and substeps >= 1, got {rate_hz}, {substeps}")
        self.spec = spec
        self.model = RobotModel(spec)
        self.n = n = spec.n
        self.rate_hz = float(rate_hz)
        self.period_s = 1.0 / self.rate_hz
        self.substeps = int(substeps)
        self.h = self.period_s / self.substeps
        self.human = human
        self.friction_on = bool(friction)
        self.friction_estimate_error = float(friction_estimate_error)
        self.gamma = spec.gear_ratios
        self.effort_limits = spec.effort_limits * float(effort_limit_scale)
        scale = np.ones(n) if friction_scale is None else np.asarray(friction_scale, dtype=float)
        if scale.shape != (n,) or np.any(scale < 0.0) or not np.all(np.isfinite(scale)):
            raise ModelError(f"friction_scale must be {n} finite values >= 0, got {friction_scale!r}")
        self._friction_true = tuple(m.friction.scaled(s) for m, s in zip(spec.modules, scale))
        width = self._sign_width(friction_sign_width)
        self.friction = FrictionModel(self._friction_true, width)                     # motor side
        self._friction_out = FrictionModel([p.scaled(g) for p, g in zip(self._friction_true, self.gamma)], width)
        self._inv_v_diverged = 1.0 / (50.0 * spec.velocity_limits)
        self._zt0, self._ztable = 0, np.zeros((0, 3))
        self._accel = self._make_accel()
        self.initial_q = spec.home_q.copy() if initial_q is None else self._check_q(initial_q, "initial_q")
        self._seed = int(seed)
        self._sensor_noise, self._dbc = bool(sensor_noise), bool(dbc_quantisation)
        self.saturated_cycles = 0
        self.reset()

    # ------------------------------------------------------------------ setup
    def _sign_width(self, override: float | None) -> np.ndarray:
        if override is not None:
            if not override > 0.0:
                raise ModelError(f"friction_sign_width must be > 0, got {override}")
            return np.full(self.n, float(override))
        rng = np.random.default_rng(12345)
        lo, hi = self.spec.lower_limits, self.spec.upper_limits
        qs = [self.spec.home_q] + [rng.uniform(lo, hi) for _ in range(16)]
        m_eff = np.min([1.0 / np.diag(np.linalg.inv(self.model.mass_matrix(q))) for q in qs], axis=0)
        breakaway = np.array([p.static + p.coulomb + p.ripple_amplitude for p in self._friction_true])
        w = self.h * self.gamma * breakaway / (SIGN_STABILITY_GAIN * m_eff)
        return np.maximum(w, SIGN_WIDTH_MIN)

    def _check_q(self, q, what: str) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        if q.shape != (self.n,) or not np.all(np.isfinite(q)):
            raise ModelError(f"{what} must be {self.n} finite joint positions, got {q!r}")
        return q.copy()

    def reset(self, q0=None, dq0=None) -> None:
        """Start at q0 [rad] (default ``initial_q``) with velocity dq0 [rad/s] (default rest), t = 0,
        zero command, sensors restarted (the same noise sequence again)."""
        q = self.initial_q.copy() if q0 is None else self._check_q(q0, "q0")
        self._k = 0
        self._q, self._dq = q, np.zeros(self.n) if dq0 is None else self._check_q(dq0, "dq0")
        self._u, self._gu = np.zeros(self.n), np.zeros(self.n)
        ss = np.random.SeedSequence(self._seed).spawn(2)
        s = self.spec.modules
        self.joint_sensors = JointSensors(
            [m.sensors.encoder_resolution for m in s], [m.sensors.velocity_cutoff_hz for m in s],
            [m.sensors.torque_noise_std for m in s], [m.sensors.torque_delay_cycles for m in s],
            self.period_s, np.random.default_rng(ss[0]), self._sensor_noise, self._dbc)
        self.force_sensor = ForceSensor(self.spec.force_noise_std, np.random.default_rng(ss[1]), self._sensor_noise, self._dbc)
        self._truth = self._evaluate_truth()
        # before the first tick the arm was held still: the τ_s history is the static torque
        tau_static = self.model.gravity(q) - self.model.handle_jacobian(q).T @ self._truth.f
        self.joint_sensors.reset(q, tau_static)
        self._samples: tuple[JointStateSample, WrenchSample] | None = None
        self._measured_k = -1

    # ------------------------------------------------------------ properties
    @property
    def t(self) -> float:
        """Current time t_k = k·T [s]."""
        return self._k * self.period_s

    @property
    def truth(self) -> PlantTruth:
        return self._truth

    def friction_true(self, i: int) -> FrictionParams:
        """True friction of joint_i (1-based), after ``friction_scale``."""
        return self._friction_true[self._index(i)]

    def friction_estimate(self, i: int) -> FrictionParams:
        """What the controllers believe for joint_i (1-based): nominal estimate × (1 + error) (f_τ kept)."""
        return self.spec.modules[self._index(i)].friction_estimate.scaled(1.0 + self.friction_estimate_error)

    def _index(self, i: int) -> int:
        if not 1 <= int(i) <= self.n:
            raise ModelError(f"joint index must be 1..{self.n}, got {i}")
        return int(i) - 1

    def energy(self) -> float:
        """Mechanical energy of the robot (links + rotors) [J]."""
        return self.model.energy(self._q, self._dq)

    # -------------------------------------------------------------- dynamics
    def _z_hd_grid(self, j: int):
        """z_Hd at t = j·h/2 (the RK4 stage grid), from a table filled 1000 periods at a time."""
        if self.human is None:
            return None
        per = 2 * self.substeps
        if not self._zt0 <= j < self._zt0 + self._ztable.shape[0]:
            self._zt0 = j - j % per
            js = self._zt0 + np.arange(per * _TABLE_PERIODS + 1)
            self._ztable = self.human.intention.positions(js * (0.5 * self.h))
        return self._ztable[j - self._zt0]

    def _make_accel(self):
        """q̈(q, q̇, γu, z_Hd) for the integrator: one closure with everything bound (hot path)."""
        m = self.model
        fm, fd, fid = m._fast_model, m._fast_data, m._fast_frame
        crba, nle, joint_jacobians = pin.crba, pin.nonLinearEffects, pin.computeJointJacobians
        frame_placement, frame_jacobian, lwa = pin.updateFramePlacement, pin.getFrameJacobian, _LWA
        fr = self._friction_out
        friction = (fr._scalar_call if fr._scalar else fr) if self.friction_on else None
        G = self.human.stiffness if self.human is not None else None
        C = self.human.damping if self.human is not None else None
        solve = _solve

        def accel(q: np.ndarray, dq: np.ndarray, gu: np.ndarray, z_hd) -> np.ndarray:
            M = crba(fm, fd, q)
            tau = gu - nle(fm, fd, q, dq)
            if friction is not None:
                tau -= friction(q, dq)
            if z_hd is not None:
                joint_jacobians(fm, fd, q)
                z = frame_placement(fm, fd, fid).translation
                J = frame_jacobian(fm, fd, fid, lwa)[:3]
                tau += J.T @ (G * (z_hd - z) - C * (J @ dq))
            return solve(M, tau)

        return accel

    def _evaluate_truth(self) -> PlantTruth:
        """Everything at the current state under the current command (once per period).

        q, q̇ and u are fresh arrays every period (never changed in place), so the truth can hold them.
        """
        q, dq, u, gu = self._q, self._dq, self._u, self._gu
        z_hd = self._z_hd_grid(self._k * 2 * self.substeps)
        M, tau_bias, z, J = self.model.hot_terms(q, dq)
        M, z, J = M.copy(), z.copy(), J.copy()
        if self.friction_on:
            net = gu - self._friction_out(q, dq)          # γ(u − f_r)
            fr = u - net / self.gamma
        else:
            net, fr = gu.copy(), np.zeros(self.n)
        dz = J @ dq
        f = np.zeros(3) if z_hd is None else self.human.force_at(z_hd, z, dz)
        ddq = _solve(M, net + J.T @ f - tau_bias)
        self._M_end, self._gu_end, self._a_end = M, gu, ddq
        tau_s = net - self.gamma * self.model.rotor_torque(q, dq, ddq)
        return PlantTruth(self.t, q, dq, ddq, tau_s, u, gu, fr, f, z, dz, z.copy() if z_hd is None else z_hd.copy())

    def step(self, effort_command) -> None:
        """Apply the joint-output torque γ·u [N·m] (clamped to the limits) over one period.

        Raises:
            ModelError: wrong shape or a non-finite command (the bridge drops those first).
            DivergenceError: the state became non-finite or |q̇ / (50 q̇_max)| > 1 (far beyond the limits).
        """
        effort = np.array(effort_command, dtype=float)   # a copy: the truth keeps it
        if effort.shape != (self.n,):
            raise ModelError(f"effort_command must have shape ({self.n},), got {effort.shape}")
        if not np.isfinite(effort).all():
            bad = int(np.flatnonzero(~np.isfinite(effort))[0])
            raise ModelError(f"effort_command[{bad}] (joint_{bad + 1}) is not finite: {effort[bad]}")
        lim = self.effort_limits
        if (np.abs(effort) > lim).any():
            effort = np.minimum(np.maximum(effort, -lim), lim)
            self.saturated_cycles += 1
        gu = effort
        if self._dbc:  # the command travels as the CAN EFFORT_COMMAND signal
            gu = np.clip(quantise_array(gu, can_scaling.EFFORT_COMMAND), -self.effort_limits, self.effort_limits)
        self._u, self._gu = gu / self.gamma, gu
        q, dq = self._q, self._dq
        h, h2, h6 = self.h, 0.5 * self.h, self.h / 6.0
        acc, grid = self._accel, self._z_hd_grid
        j0 = self._k * 2 * self.substeps
        # first stage: the state is the one the truth was evaluated at; only the command changed
        a1 = self._a_end + _solve(self._M_end, gu - self._gu_end)
        for s in range(self.substeps):
            j = j0 + 2 * s
            if s > 0:
                a1 = acc(q, dq, gu, grid(j))
            zm = grid(j + 1)
            v2 = dq + h2 * a1
            a2 = acc(q + h2 * dq, v2, gu, zm)
            v3 = dq + h2 * a2
            a3 = acc(q + h2 * v2, v3, gu, zm)
            v4 = dq + h * a3
            a4 = acc(q + h * v3, v4, gu, grid(j + 2))
            q = q + h6 * (dq + 2.0 * (v2 + v3) + v4)
            dq = dq + h6 * (a1 + 2.0 * (a2 + a3) + a4)
        d = dq * self._inv_v_diverged
        if not (d @ d <= 1.0 and math.isfinite(q @ q)):   # NaN fails both comparisons
            raise DivergenceError(f"plant state diverged at t = {self.t + self.period_s:.4f} s: q = {q}, dq = {dq}")
        self._q, self._dq = q, dq
        self._k += 1
        self._truth = self._evaluate_truth()

    # --------------------------------------------------------------- sensors
    def measure(self, stamp_ns: int) -> tuple[JointStateSample, WrenchSample]:
        """Sensor readings at the current tick, stamped ``stamp_ns`` (same stamp on both)."""
        if self._measured_k == self._k and self._samples is not None:
            js, wr = self._samples
            return (JointStateSample(stamp_ns, js.position.copy(), js.velocity.copy(), js.effort.copy()),
                    WrenchSample(stamp_ns, wr.force.copy(), False))
        tr = self._truth
        qm, vm, tau_m = self.joint_sensors.sample(tr.q, tr.tau_s)
        fm = self.force_sensor.sample(tr.f)
        self._samples = (JointStateSample(stamp_ns, qm, vm, tau_m), WrenchSample(stamp_ns, fm, False))
        self._measured_k = self._k
        js, wr = self._samples
        return (JointStateSample(stamp_ns, qm.copy(), vm.copy(), tau_m.copy()), WrenchSample(stamp_ns, fm.copy(), False))


def make_plant(scenario, seed: int | None = None) -> Plant:
    """The plant a scenario describes (robot, human, sensors, friction options, seed).

    See :func:`mrm_sim.scenario_plant.plant_from_scenario`.
    """
    from mrm_sim.scenario_plant import plant_from_scenario

    return plant_from_scenario(scenario, seed)
