"""The emulated robot + human plant (ROS-free), integrated in lockstep with the controllers.

API::

    plant = make_plant(scenario, seed=None)     # Scenario → Plant (robot, human, sensors, seed)
    plant = Plant(spec, rate_hz=1000.0, substeps=1, integrator="imex" | "rk4", human=HumanLimb(...) | None,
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

Integrator (``mrm_sim.integrators``): ``substeps`` steps per control period (h = T/substeps),
the command held (zero-order hold) and the human's z_Hd evaluated exactly at the stage
times, either classical RK4 (``integrator="rk4"``) or RK4 made linearly implicit in the
stiff friction (``"imex"``, a Rosenbrock-W method that is exactly RK4 without friction).
The friction sign is regularised (``tanh(q̇/w)``); for ``rk4`` w is chosen so the friction
slope stays inside RK4's stability region at h, for ``imex`` it is the width RK4 needs at
h = T/2, whatever the step (see ``mrm_description.friction`` and docs/robots.md).
The hot path is in ``mrm_sim.kernels`` (floats for n ≤ 3, numpy beyond).
"""

from __future__ import annotations

import math

import numpy as np

from mrm_common import can_scaling
from mrm_common.errors import DivergenceError, ModelError
from mrm_common.signals import JointStateSample, WrenchSample
from mrm_sim import integrators
from mrm_description.friction import FrictionModel, FrictionParams
from mrm_sim.human import HumanLimb
from mrm_sim.array_kernel import ArrayKernel
from mrm_sim.kernels import FLOAT_KERNEL_MAX_JOINTS, FloatKernel, solve_small
from mrm_description.model import RobotModel
from mrm_description.robot_spec import RobotSpec
from mrm_sim.sensors import ForceSensor, JointSensors, quantise_array
from mrm_sim.truth import PlantTruth

__all__ = ["Plant", "PlantTruth"]

SIGN_WIDTH_MIN = 1e-3      # rad/s, floor of the friction sign regularisation
SIGN_STABILITY_GAIN = 1.5  # λ_max·h kept ≤ this (RK4 real-axis limit 2.78)
_TABLE_PERIODS = 100       # z_Hd table length [control periods]
# (a refill is one vectorised call: 1000 periods took ≈ 0.54 ms at once — in real time at 1 kHz it slipped
# the tick before every second of the run; 100 periods ≈ 0.11 ms every 0.1 s, +0.5 µs per period amortised)


class Plant:
    """Robot (links + rotors, friction, sensors) and human, stepped once per control period.

    Args:
        spec: the module chain.
        rate_hz: control rate [Hz]; substeps: integrator steps per period.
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
        integrator: ``"rk4"`` or ``"imex"`` (see the module docstring).
        torque_sensor_gain, torque_sensor_offset: τ_s reading = gain·τ_s + offset [N·m] per joint
            (scalar or (n,); a calibration error of the true plant, ``plant.mismatch``).
    """

    def __init__(self, spec: RobotSpec, rate_hz: float = 1000.0, substeps: int = 1, human: HumanLimb | None = None,
                 friction: bool = True, friction_scale=None, friction_estimate_error: float = 0.0,
                 sensor_noise: bool = True, dbc_quantisation: bool = False, effort_limit_scale: float = 1.0,
                 seed: int = 0, initial_q=None, friction_sign_width: float | None = None,
                 integrator: str = "imex", torque_sensor_gain=1.0, torque_sensor_offset=0.0) -> None:
        if not (rate_hz > 0.0 and math.isfinite(rate_hz)) or int(substeps) < 1:
            raise ModelError(f"rate_hz must be > 0 and substeps >= 1, got {rate_hz}, {substeps}")
        if integrator not in integrators.INTEGRATORS:
            raise ModelError(f"integrator must be one of {integrators.INTEGRATORS}, got {integrator!r}")
        self.integrator = integrator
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
        self._zt0 = 0
        self._ztable: list[list[float]] | list[np.ndarray] = []   # z_Hd rows: float lists (n ≤ 3) or arrays
        self._setup_hot_path()
        self.initial_q = spec.home_q.copy() if initial_q is None else self._check_q(initial_q, "initial_q")
        self._seed = int(seed)
        self._sensor_noise, self._dbc = bool(sensor_noise), bool(dbc_quantisation)
        self._tau_gain = np.broadcast_to(np.asarray(torque_sensor_gain, dtype=float), (n,)).copy()
        self._tau_offset = np.broadcast_to(np.asarray(torque_sensor_offset, dtype=float), (n,)).copy()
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
        # rk4: λ_max·h ≤ 1.5 at its own step. imex is stable for any λh, so w keeps the value
        # RK4 needs at h = T/2 (the former default), whatever the step: the same friction physics.
        h_w = 0.5 * self.period_s if self.integrator == "imex" else self.h
        w = h_w * self.gamma * breakaway / (SIGN_STABILITY_GAIN * m_eff)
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
        self._lists: tuple[list[float], list[float], list[float]] | None = None   # (q, q̇, γu) of the float kernel
        ss = np.random.SeedSequence(self._seed).spawn(2)
        s = self.spec.modules
        self.joint_sensors = JointSensors(
            [m.sensors.encoder_resolution for m in s], [m.sensors.velocity_cutoff_hz for m in s],
            [m.sensors.torque_noise_std for m in s], [m.sensors.torque_delay_cycles for m in s],
            self.period_s, np.random.default_rng(ss[0]), self._sensor_noise, self._dbc, self._tau_gain,
            self._tau_offset)
        self.force_sensor = ForceSensor(self.spec.force_noise_std, np.random.default_rng(ss[1]), self._sensor_noise, self._dbc)
        self._truth = self._evaluate_truth()
        # before the first tick the arm was held still: the τ_s history is the static torque
        tau_static = self.model.gravity(q) - self.model.handle_jacobian(q).T @ self._truth.f
        self.joint_sensors.reset(q, tau_static)
        self._samples: tuple | None = None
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
    def _z_hd_period(self, k: int) -> list:
        """z_Hd on the stage grid of period k, t = k·T + i·h/2 for i = 0..2·substeps (a list of
        2·substeps + 1 rows), from a table filled _TABLE_PERIODS periods at a time; None rows without a human."""
        if self.human is None:
            return self._no_human
        per = self._per
        i0 = k * per - self._zt0
        if not (0 <= i0 and i0 + per < len(self._ztable)):
            self._zt0, i0 = k * per, 0
            js = self._zt0 + np.arange(per * _TABLE_PERIODS + 1)
            table = self.human.intention.positions(js * (0.5 * self.h))
            self._ztable = table.tolist() if self._floats else list(table)
        return self._ztable[i0:i0 + per + 1]

    def _setup_hot_path(self) -> None:
        """Kernel (floats for n ≤ 3) and period integrator, everything bound once."""
        self._floats = self.n <= FLOAT_KERNEL_MAX_JOINTS
        hu = self.human
        kernel_cls = FloatKernel if self._floats else ArrayKernel
        self._kernel: FloatKernel | ArrayKernel = kernel_cls(
            self.model, self._friction_out if self.friction_on else None,
            None if hu is None else hu.stiffness, None if hu is None else hu.damping)
        self._period = integrators.period_function(self.integrator, self.n, self._floats,
                                                   getattr(self._kernel, "inverse", None))
        m = self.model
        self._fm, self._fd, self._fid = m._fast_model, m._fast_data, m._fast_frame
        self._gamma_list = self.gamma.tolist()
        self._imex = self.integrator == "imex"
        self._shape = (self.n,)
        self._per = 2 * self.substeps
        self._no_human = [None] * (self._per + 1)
        self._lim_list = self.effort_limits.tolist()
        self._inv_v_list = self._inv_v_diverged.tolist()

    def _start_terms(self, q, dq, gu, z_hd):
        """(q̈, M, D) at a substep start (imex, substeps > 1): M and the friction slope D."""
        a = self._kernel.accel(q, dq, gu, z_hd)
        M = self._fd.M.tolist() if self._floats else self._fd.M.copy()
        return a, M, self._kernel.friction_slope(q, dq)

    def _evaluate_truth(self) -> PlantTruth:
        """Everything at the current state under the current command (once per period).

        q, q̇ and u are fresh arrays every period (never changed in place), so the truth can hold them.
        """
        q, dq, gu = self._q, self._dq, self._gu
        self._zs = zs = self._z_hd_period(self._k)   # the stage grid of the coming period
        z_hd = zs[0]
        kernel = self._kernel
        self._gu_end: list[float] | np.ndarray
        if isinstance(kernel, FloatKernel):   # ⇔ self._floats
            lists = self._lists or (q.tolist(), dq.tolist(), gu.tolist())
            M, a, self._D_end, fr, net, f, z, dz, z_hd = kernel.truth_terms(q, dq, gu, z_hd, self._imex, lists)
            self._gu_end = lists[2]
        else:
            M, a, self._D_end, fr, net, f, z, dz, z_hd = kernel.truth_terms(q, dq, gu, z_hd, self._imex)
            self._gu_end = gu
        self._lists = None
        self._M_end, self._a_end = M, a
        ddq = np.array(a)
        tau_s = np.array(net) - self.gamma * self.model.rotor_torque(q, dq, ddq)
        if self._floats:
            f_motor = np.array([x / g for x, g in zip(fr, self._gamma_list)])
            f, z, dz, z_hd = np.array(f), np.array(z), np.array(dz), np.array(z_hd)
        else:
            f_motor = fr / self.gamma
        return PlantTruth(self._k * self.period_s, q, dq, ddq, tau_s, self._u, gu, f_motor, f, z, dz, z_hd)

    def step(self, effort_command) -> None:
        """Apply the joint-output torque γ·u [N·m] (clamped to the limits) over one period.

        Raises:
            ModelError: wrong shape or a non-finite command (the bridge drops those first).
            DivergenceError: the state became non-finite or |q̇ / (50 q̇_max)| > 1 (far beyond the limits).
        """
        effort = np.array(effort_command, dtype=float)   # a copy: the truth keeps it
        if effort.shape != self._shape:
            raise ModelError(f"effort_command must have shape ({self.n},), got {effort.shape}")
        el = effort.tolist()
        if not math.isfinite(sum(el)):                   # cheap test first; a huge finite sum passes below
            bad = [i for i, x in enumerate(el) if not math.isfinite(x)]
            if bad:
                raise ModelError(f"effort_command[{bad[0]}] (joint_{bad[0] + 1}) is not finite: {el[bad[0]]}")
        if any(x > m or x < -m for x, m in zip(el, self._lim_list)):
            effort = np.minimum(np.maximum(effort, -self.effort_limits), self.effort_limits)
            self.saturated_cycles += 1
        gu = effort
        if self._dbc:  # the command travels as the CAN EFFORT_COMMAND signal
            gu = np.clip(quantise_array(gu, can_scaling.EFFORT_COMMAND), -self.effort_limits, self.effort_limits)
        self._u, self._gu = gu / self.gamma, gu
        start = (self._M_end, self._D_end, self._start_terms)
        zs = self._zs
        kernel = self._kernel
        # first stage: the state is the one the truth was evaluated at; only the command changed
        if isinstance(kernel, FloatKernel):   # ⇔ self._floats
            gul = gu.tolist()
            du = solve_small(self._M_end, [x - y for x, y in zip(gul, self._gu_end)])
            a1 = [a + d for a, d in zip(self._a_end, du)]
            ql, vl = self._period(kernel.accel, self._q.tolist(), self._dq.tolist(), gul, a1, self.h,
                                  self.substeps, zs, start)
            ok = math.isfinite(sum(ql)) and sum([(v * r) ** 2 for v, r in zip(vl, self._inv_v_list)]) <= 1.0
            q, dq = np.array(ql), np.array(vl)
            self._lists = (ql, vl, gul)
        else:
            a1 = self._a_end + kernel.solve(self._M_end, gu - self._gu_end)
            q, dq = self._period(kernel.accel, self._q, self._dq, gu, a1, self.h,
                                 self.substeps, zs, start)
            d = dq * self._inv_v_diverged
            ok = d @ d <= 1.0 and math.isfinite(q @ q)
        if not ok:   # NaN fails both comparisons
            raise DivergenceError(f"plant state diverged at t = {self.t + self.period_s:.4f} s: q = {q}, dq = {dq}")
        self._q, self._dq = q, dq
        self._k += 1
        self._truth = self._evaluate_truth()

    # --------------------------------------------------------------- sensors
    def measure(self, stamp_ns: int) -> tuple[JointStateSample, WrenchSample]:
        """Sensor readings at the current tick, stamped ``stamp_ns`` (same stamp on both).

        The arrays are the caller's (fresh each call); a repeated call at the same tick returns
        the same readings again.
        """
        if self._measured_k != self._k or self._samples is None:
            tr = self._truth
            js = self.joint_sensors
            if js.dbc:
                self._samples = (*js.sample(tr.q, tr.tau_s), self.force_sensor.sample(tr.f))
            else:
                self._samples = (*js.sample_lists(tr.q, tr.tau_s), self.force_sensor.sample(tr.f))
            self._measured_k = self._k
        qm, vm, tm, fm = self._samples       # private: lists or arrays never handed out
        array = np.array
        return JointStateSample(stamp_ns, array(qm), array(vm), array(tm)), WrenchSample(stamp_ns, array(fm), False)
