"""Rigid-body dynamics of a module chain with its rotors, from ONE Lagrangian.

Construction (why it is energy-consistent): the link-only Pinocchio model is
built from the generated URDF (``pinocchio.buildModelFromXML``), so
``robot_description`` and the dynamics never disagree. An *augmented* model
adds, for every joint i, one extra revolute joint ``rotor_i``: a child of the
link that carries joint i (link i−1, or the base), placed at joint i's frame,
spinning about the rotor axis v_mi, with the rotor's inertia I_m·v_mi v_miᵀ and
no mass (the rotor mass and its transverse inertia are part of the carrier's
link data). The gear is the holonomic constraint θ_i = γ_i q_i, so the
augmented coordinates are q_aug = S q with a constant S (1 on link joints,
γ_i on rotor joints). With L(q, q̇) = L_aug(S q, S q̇):

    M(q) = Sᵀ M_aug(Sq) S,   h(q, q̇) = Sᵀ nle_aug(Sq, Sq̇),
    generalised motor force = Sᵀ [0; u − f_r] = γ (u − f_r),

which contains the rotor kinetic energy *including its carrier's motion* and
the rotor reaction on the carrier, i.e. eq. (4)'s I_c = I_m(Σ D q̈ + Σ Θ q̇ q̇),
with every term the Lagrangian implies (the paper keeps only those on row i).

Joint torque sensor: τ_s,i is the torque the gearbox output transmits to link i
(the gear's constraint torque). The rotor's own balance, I_m ω̇_ri·v_mi =
u_i − f_ri − τ_s,i/γ_i (eq. (1)), gives τ_s = γ (u − f_r − τ_rotor) with
τ_rotor the rotor rows of the augmented inverse dynamics. The human force
acts on the link side (tool0), so τ_s contains it.

Units: q [rad], q̇ [rad/s], u and f_r motor side [N·m], generalised forces and
τ_s joint-output side [N·m], handle force [N] in base_link.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from mrm_common.errors import ModelError
from mrm_description.robot_spec import RobotSpec
from mrm_description.urdf import read_rotors

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


class RobotModel:
    """Dynamics of a module chain (links from the URDF plus rotors).

    Args:
        spec: the module chain; its URDF (``spec.to_urdf()``) is what is modelled.

    Attributes:
        n: number of joints.
        urdf: the URDF text the model was built from.
        gear_ratios, rotor_inertias: γ and I_m per joint, read back from the URDF.
        link_model, aug_model: Pinocchio models (link-only; links + rotors).
    """

    def __init__(self, spec: RobotSpec) -> None:
        self.spec: RobotSpec | None = spec
        self._build(spec.to_urdf())

    @classmethod
    def from_urdf(cls, urdf: str) -> RobotModel:
        """A model from URDF text alone (as published on ``robot_description``)."""
        self = cls.__new__(cls)
        self.spec = None
        self._build(urdf)
        return self

    # ------------------------------------------------------------------ build
    def _build(self, urdf: str) -> None:
        self.urdf = urdf
        try:
            lm = pin.buildModelFromXML(urdf)
        except (RuntimeError, ValueError) as exc:
            raise ModelError(f"Pinocchio cannot build the URDF: {exc}") from exc
        rotors, gravity = read_rotors(urdf)
        lm.gravity = pin.Motion(np.concatenate([gravity, np.zeros(3)]))
        self.n = n = lm.nv
        if lm.nq != n or lm.njoints != n + 1:
            raise ModelError("every joint must be a 1-DoF revolute joint (no continuous or floating joints)")
        self.joint_names = [lm.names[j] for j in range(1, n + 1)]
        missing = [name for name in self.joint_names if name not in rotors]
        if missing:
            raise ModelError(f"no transmission (gear ratio, rotor inertia) for {missing}")
        self.link_model, self.link_data = lm, lm.createData()
        self.gear_ratios = np.array([rotors[name].gear_ratio for name in self.joint_names])
        self.rotor_inertias = np.array([rotors[name].inertia for name in self.joint_names])
        self.rotor_axes_local = np.array([rotors[name].axis for name in self.joint_names])
        # joint axes in their own frames, from the motion subspace at q = 0
        pin.computeJointJacobians(lm, self.link_data, np.zeros(n))
        self.joint_axes_local = np.array([
            pin.getJointJacobian(lm, self.link_data, j, pin.ReferenceFrame.LOCAL)[3:, j - 1] for j in range(1, n + 1)
        ])
        self.tool_frame_link = lm.getFrameId("tool0")
        if self.tool_frame_link >= len(lm.frames):
            raise ModelError("the URDF has no 'tool0' frame")

        am = pin.Model()
        am.name = lm.name + "_with_rotors"
        am.gravity = lm.gravity
        link_to_aug = {0: 0}
        self._rotor_jid: list[int] = []
        for j in range(1, n + 1):
            parent = link_to_aug[lm.parents[j]]
            placement = lm.jointPlacements[j]
            a = self.rotor_axes_local[j - 1]
            rid = am.addJoint(parent, pin.JointModelRevoluteUnaligned(a), placement, f"rotor_{j}")
            am.appendBodyToJoint(rid, pin.Inertia(0.0, np.zeros(3), self.rotor_inertias[j - 1] * np.outer(a, a)),
                                 pin.SE3.Identity())
            jid = am.addJoint(parent, lm.joints[j], placement, lm.names[j])
            am.appendBodyToJoint(jid, lm.inertias[j], pin.SE3.Identity())
            link_to_aug[j] = jid
            self._rotor_jid.append(rid)
        self._link_jid = [link_to_aug[j] for j in range(1, n + 1)]
        tf = lm.frames[self.tool_frame_link]
        self.tool_frame_aug = am.addFrame(pin.Frame("tool0", link_to_aug[tf.parentJoint], tf.placement, pin.FrameType.OP_FRAME))
        self.aug_model, self.aug_data = am, am.createData()
        self.link_v = np.array([am.joints[j].idx_v for j in self._link_jid])
        self.rotor_v = np.array([am.joints[j].idx_v for j in self._rotor_jid])
        S = np.zeros((am.nv, n))
        S[self.link_v, np.arange(n)] = 1.0
        S[self.rotor_v, np.arange(n)] = self.gear_ratios
        self.S = S
        self.ST = np.ascontiguousarray(S.T)
        self._build_mimic(lm, tf)

    def _build_mimic(self, lm: pin.Model, tf: pin.Frame) -> None:
        """The same constrained system as Pinocchio mimic joints (rotor_i mimics joint_i × γ_i).

        Pinocchio's crba/nle then return M and h directly in the n coordinates, without
        the S projection: the plant's hot path uses it; tests check it equals Sᵀ(·)S.
        Order: all link joints, then the rotors outermost first (a valid depth-first
        order in which every mimic joint comes after the joint it mimics).
        """
        n = self.n
        fm = pin.Model()
        fm.gravity = lm.gravity
        for j in range(1, n + 1):
            jid = fm.addJoint(lm.parents[j], lm.joints[j], lm.jointPlacements[j], lm.names[j])
            fm.appendBodyToJoint(jid, lm.inertias[j], pin.SE3.Identity())
        for j in range(n, 0, -1):
            a = self.rotor_axes_local[j - 1]
            rid = fm.addJoint(lm.parents[j], pin.JointModelRevoluteUnaligned(a), lm.jointPlacements[j], f"rotor_{j}")
            fm.appendBodyToJoint(rid, pin.Inertia(0.0, np.zeros(3), self.rotor_inertias[j - 1] * np.outer(a, a)),
                                 pin.SE3.Identity())
        fid = fm.addFrame(pin.Frame("tool0", tf.parentJoint, tf.placement, pin.FrameType.OP_FRAME))
        for j in range(1, n + 1):
            fm = pin.transformJointIntoMimic(fm, j, fm.getJointId(f"rotor_{j}"), float(self.gear_ratios[j - 1]), 0.0)
        if fm.nv != n:
            raise ModelError("building the mimic-joint model failed")
        self._fast_model, self._fast_data, self._fast_frame = fm, fm.createData(), fid

    # ------------------------------------------------------------- dynamics
    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """M(q) = Sᵀ M_aug S, joint-output side [kg·m²], (n, n) symmetric."""
        Ma = pin.crba(self.aug_model, self.aug_data, self.S @ q)
        return self.ST @ Ma @ self.S

    def bias(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """h(q, q̇): Coriolis, centrifugal (incl. rotor gyroscopic terms) and gravity [N·m], (n,)."""
        return self.ST @ pin.nonLinearEffects(self.aug_model, self.aug_data, self.S @ q, self.S @ dq)

    def generalised_force(self, q: np.ndarray, u_motor: np.ndarray, f_ext: np.ndarray | None,
                          friction_motor: np.ndarray | None) -> np.ndarray:
        """γ(u − f_r) + J_zᵀ f [N·m]: motor torque, friction and the handle force, joint-output side."""
        tau = np.asarray(u_motor, dtype=float).copy()
        if friction_motor is not None:
            tau -= friction_motor
        tau *= self.gear_ratios
        if f_ext is not None:
            tau += self.handle_jacobian(q).T @ f_ext
        return tau

    def forward_dynamics(self, q: np.ndarray, dq: np.ndarray, u_motor: np.ndarray,
                         f_ext: np.ndarray | None = None, friction_motor: np.ndarray | None = None) -> np.ndarray:
        """q̈ from M q̈ + h = γ(u − f_r) + J_zᵀ f.

        Args:
            q, dq: joint state [rad], [rad/s].
            u_motor: motor-shaft torque u [N·m] (motor side).
            f_ext: force on the handle (tool0 origin) in base_link [N], or None.
            friction_motor: motor-side friction torque f_r [N·m], or None.
        """
        tau = self.generalised_force(q, u_motor, f_ext, friction_motor)
        return np.linalg.solve(self.mass_matrix(q), tau - self.bias(q, dq))

    def rotor_torque(self, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> np.ndarray:
        """I_m ω̇_ri·v_mi = I_m(γ q̈_i + Σ D q̈ + Σ Θ q̇ q̇): torque spinning rotor i up [N·m], motor side.

        The rotor rows of the augmented inverse dynamics rnea_aug(Sq, Sq̇, Sq̈) (rotors are
        massless, so gravity does not enter).
        """
        tau = pin.rnea(self.aug_model, self.aug_data, self.S @ q, self.S @ dq, self.S @ ddq)
        return tau[self.rotor_v]

    def sensor_torque(self, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray, u_motor: np.ndarray,
                      friction_motor: np.ndarray | None = None) -> np.ndarray:
        """τ_s: link-side torque through each gearbox output (what the torque sensor reads) [N·m].

        τ_s = γ(u − f_r − τ_rotor); consistent with ``forward_dynamics`` when ``ddq`` came from it.
        """
        tau = np.asarray(u_motor, dtype=float) - self.rotor_torque(q, dq, ddq)
        if friction_motor is not None:
            tau = tau - friction_motor
        return self.gear_ratios * tau

    # ------------------------------------------------------ hot path (plant)
    def terms(self, q: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """M, h, handle position z [m] and handle Jacobian J_z (3, n) in one pass (copies)."""
        M, h, z, J = self.hot_terms(q, dq)
        return M.copy(), h.copy(), z.copy(), J.copy()

    def hot_terms(self, q: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """As :meth:`terms` from the mimic-joint model, without copies: the arrays are only
        valid until the next call (plant integrator hot path)."""
        fm, d = self._fast_model, self._fast_data
        M = pin.crba(fm, d, q)
        h = pin.nonLinearEffects(fm, d, q, dq)
        pin.computeJointJacobians(fm, d, q)       # joint placements and Jacobians for the frame
        z = pin.updateFramePlacement(fm, d, self._fast_frame).translation
        J = pin.getFrameJacobian(fm, d, self._fast_frame, _LWA)[:3]
        return M, h, z, J

    # ------------------------------------------------------------ kinematics
    def handle_position(self, q: np.ndarray) -> np.ndarray:
        """z = ξ(q): tool0 origin in base_link [m], (3,)."""
        pin.framesForwardKinematics(self.link_model, self.link_data, q)
        return self.link_data.oMf[self.tool_frame_link].translation.copy()

    def handle_jacobian(self, q: np.ndarray) -> np.ndarray:
        """∂z/∂q, linear velocity of tool0 in base_link axes, (3, n)."""
        J = pin.computeFrameJacobian(self.link_model, self.link_data, q, self.tool_frame_link, _LWA)
        return J[:3].copy()

    def handle_velocity(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """ż [m/s], (3,)."""
        return self.handle_jacobian(q) @ dq

    def joint_axes_world(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(v_l, v_m): unit joint axes and rotor axes in base_link, each (n, 3)."""
        pin.forwardKinematics(self.aug_model, self.aug_data, self.S @ q)
        om = self.aug_data.oMi
        v_l = np.array([om[j].rotation @ a for j, a in zip(self._link_jid, self.joint_axes_local)])
        v_m = np.array([om[j].rotation @ a for j, a in zip(self._rotor_jid, self.rotor_axes_local)])
        return v_l, v_m

    def coupling_D(self, q: np.ndarray) -> np.ndarray:
        """Eq. (4): D[i, j] = v_miᵀ v_lj for j < i (0 elsewhere), (n, n)."""
        v_l, v_m = self.joint_axes_world(q)
        return np.tril(v_m @ v_l.T, k=-1)

    def coupling_Theta(self, q: np.ndarray) -> np.ndarray:
        """Eq. (4): Θ[i, k, j] = v_miᵀ (v_lk × v_lj) for k < j < i (0 elsewhere), (n, n, n)."""
        v_l, v_m = self.joint_axes_world(q)
        n = self.n
        T = np.zeros((n, n, n))
        for i in range(n):
            for j in range(1, i):
                for k in range(j):
                    T[i, k, j] = v_m[i] @ np.cross(v_l[k], v_l[j])
        return T

    # ---------------------------------------------------------------- energy
    def kinetic_energy(self, q: np.ndarray, dq: np.ndarray) -> float:
        """½ q̇ᵀ M q̇ (links and rotors) [J]."""
        return 0.5 * float(dq @ self.mass_matrix(q) @ dq)

    def potential_energy(self, q: np.ndarray) -> float:
        """Gravitational potential energy of the links [J] (rotors are massless here)."""
        return float(pin.computePotentialEnergy(self.link_model, self.link_data, q))

    def energy(self, q: np.ndarray, dq: np.ndarray) -> float:
        """Total mechanical energy [J]."""
        return self.kinetic_energy(q, dq) + self.potential_energy(q)

    # ------------------------------------------------ link-only (controllers)
    def link_mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """Links only (no rotors) [kg·m²], (n, n)."""
        return pin.crba(self.link_model, self.link_data, q).copy()

    def link_bias(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Links only: Coriolis, centrifugal and gravity [N·m], (n,)."""
        return pin.nonLinearEffects(self.link_model, self.link_data, q, dq).copy()

    def gravity(self, q: np.ndarray) -> np.ndarray:
        """Generalised gravity torque g(q) [N·m] (the rotors add none), (n,)."""
        return pin.computeGeneralizedGravity(self.link_model, self.link_data, q).copy()

    def rotor_mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """The rotors' part M − M_link [kg·m²], (n, n)."""
        return self.mass_matrix(q) - self.link_mass_matrix(q)
