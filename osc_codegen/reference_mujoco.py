"""MuJoCo's numbers for the same quantities, for a package generated from an MJCF file.

The joint-space quantities come from MuJoCo's own functions on the compiled model:
M by ``mj_fullM``, the task Jacobian by ``mj_jac`` at the task point, J̇ q̇ by
``mj_jacDot``, ``h = C q̇ + g`` and ``g`` by MuJoCo's ``qfrc_bias`` (``mj_rne`` at zero
acceleration); the operational-space ones are then formed as for Pinocchio
(reference.assemble). Joints the package keeps locked are held at their values with
zero velocity, and their rows and columns are left out.

Coordinates: a hinge or slide is MuJoCo's ``qpos`` itself. A free joint's ``qpos`` is
``[x y z qw qx qy qz]`` and its ``qvel`` ``[v_world, ω_body]``, against the package's
``[x y z qx qy qz qw]`` and ``[v_body, ω_body]``: with ``q̇_mj = T q̇``,
``T = diag(R, 1, …)``, ``M = Tᵀ M_mj T``, ``h = Tᵀ (h_mj + M_mj Ṫ q̇)``,
``J = J_mj T`` and ``J̇ q̇ = J̇_mj T q̇ + J_mj Ṫ q̇``, where ``Ṫ q̇ = [R (ω × v); 0]``.
"""

from __future__ import annotations

import numpy as np

from .mjcf import BALL, FREE, dofs
from .reference import Reference


class MujocoReference(Reference):
    """MuJoCo evaluated on the compiled model of the file a package was generated from."""

    def __init__(self, robot, options):
        import mujoco

        super().__init__(robot.reference, robot.reference_frame, options.frame, options.task_indices,
                         robot.chain.joints)
        self._mj = mujoco
        self.m = robot.mujoco.mujoco_model
        self.d = mujoco.MjData(self.m)
        self.m.opt.gravity[:] = robot.chain.gravity
        self.world = options.frame == "world"
        joint_id = {mujoco.mj_id2name(self.m, mujoco.mjtObj.mjOBJ_JOINT, j): j for j in range(self.m.njnt)}
        for name, value in robot.spec.armature:
            self.m.dof_armature[self.m.jnt_dofadr[joint_id[name]]] = value
        moving = ((robot.chain.base.joint,) if robot.chain.base is not None else ()) + tuple(robot.chain.joints)
        self._free = [joint_id[name] for name in moving]
        self._dofs = np.concatenate([np.arange(self.m.jnt_dofadr[j],
                                               self.m.jnt_dofadr[j] + dofs(int(self.m.jnt_type[j])))
                                     for j in self._free]).astype(int)
        self._qpos0 = self._locked_qpos(dict(robot.chain.locked), joint_id)
        self._body, self._offset = self._task_point(robot, mujoco)

    def _locked_qpos(self, locked: dict[str, float], joint_id: dict[str, int]) -> np.ndarray:
        """MuJoCo's qpos with every locked joint at its value (a ball joint at rest)."""
        qpos = np.zeros(self.m.nq)
        for name, j in joint_id.items():
            adr, kind = self.m.jnt_qposadr[j], int(self.m.jnt_type[j])
            if kind in (FREE, BALL):
                qpos[adr + (3 if kind == FREE else 0)] = 1.0  # w of an identity quaternion
            else:
                qpos[adr] = locked.get(name, 0.0)
        return qpos

    def _task_point(self, robot, mujoco):
        """The MuJoCo body that carries the task frame, and the frame's placement
        ``(R, p)`` in that body's site or body frame."""
        import pinocchio as pin

        tip = robot.spec.tip
        site = mujoco.mj_name2id(self.m, mujoco.mjtObj.mjOBJ_SITE, tip)
        body = mujoco.mj_name2id(self.m, mujoco.mjtObj.mjOBJ_BODY, tip)
        if site < 0 and body < 0:
            raise ValueError(f"tip '{tip}' is neither a MuJoCo site nor a body")
        offset = pin.SE3.Identity()
        if robot.spec.tip_offset:
            x, y, z, roll, pitch, yaw = robot.spec.tip_offset
            offset = pin.SE3(pin.rpy.rpyToMatrix(roll, pitch, yaw), np.array([x, y, z]))
        self._site = site
        return (int(self.m.site_bodyid[site]) if site >= 0 else body), offset

    def _state(self, q: np.ndarray, qd: np.ndarray):
        """MuJoCo's qpos and qvel of the package's ``(q, q̇)``, and ``T``, ``Ṫ q̇``."""
        qpos, qvel = self._qpos0.copy(), np.zeros(self.m.nv)
        T = np.eye(len(self._dofs))
        Tdot_qd = np.zeros(len(self._dofs))
        k = v = 0
        for j in self._free:
            adr, kind = self.m.jnt_qposadr[j], int(self.m.jnt_type[j])
            if kind == FREE:
                x, y, z, qx, qy, qz, qw = q[k:k + 7]
                qpos[adr:adr + 7] = [x, y, z, qw, qx, qy, qz]
                quaternion = np.array([qw, qx, qy, qz]) / np.linalg.norm([qw, qx, qy, qz])
                R = np.zeros(9)
                self._mj.mju_quat2Mat(R, quaternion)
                R = R.reshape(3, 3)
                T[v:v + 3, v:v + 3] = R
                Tdot_qd[v:v + 3] = R @ np.cross(qd[v + 3:v + 6], qd[v:v + 3])
                k, v = k + 7, v + 6
            else:
                qpos[adr] = q[k]
                k, v = k + 1, v + 1
        qvel[self._dofs] = T @ qd
        return qpos, qvel, T, Tdot_qd

    def joint_space(self, q: np.ndarray, qd: np.ndarray):
        mj, m, d, dofs = self._mj, self.m, self.d, self._dofs
        qpos, qvel, T, Tdot_qd = self._state(q, qd)
        d.qpos[:], d.qvel[:] = qpos, 0.0
        mj.mj_forward(m, d)
        g = T.T @ d.qfrc_bias[dofs]
        d.qvel[:] = qvel
        mj.mj_forward(m, d)
        full = np.zeros((m.nv, m.nv))
        mj.mj_fullM(m, d, full)
        M_mj = full[np.ix_(dofs, dofs)]
        h = T.T @ (d.qfrc_bias[dofs] + M_mj @ Tdot_qd)
        frame_R, frame_p = self._frame()
        point = frame_p
        jacp, jacr, dotp, dotr = (np.zeros((3, m.nv)) for _ in range(4))
        mj.mj_jac(m, d, jacp, jacr, point, self._body)
        mj.mj_jacDot(m, d, dotp, dotr, point, self._body)
        J_mj, Jdot_mj = np.vstack([jacp, jacr])[:, dofs], np.vstack([dotp, dotr])[:, dofs]
        J = J_mj @ T
        bias = Jdot_mj @ (T @ qd) + J_mj @ Tdot_qd
        if not self.world:  # the task frame's own axes: J = R̂ᵀ J_w, and d/dt(R̂ᵀ) J_w q̇ = −R̂ᵀ (ω × ·)
            velocity = J @ qd
            omega = velocity[3:]
            bias = bias - np.concatenate([np.cross(omega, velocity[:3]), np.zeros(3)])
            rotate = np.kron(np.eye(2), frame_R.T)
            J, bias = rotate @ J, rotate @ bias
        rows = self.rows
        return J[rows], T.T @ M_mj @ T, bias[rows], h, g, frame_p, frame_R

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        return self.joint_space(q, np.zeros(len(self._dofs)))[0]

    def _frame(self):
        """The task frame's rotation (root ← frame) and origin in the world, after mj_forward."""
        d = self.d
        if self._site >= 0:
            R, p = d.site_xmat[self._site].reshape(3, 3), d.site_xpos[self._site]
        else:
            R, p = d.xmat[self._body].reshape(3, 3), d.xpos[self._body]
        return R @ self._offset.rotation, p + R @ self._offset.translation

    def values(self, q: np.ndarray, qd: np.ndarray, payload: np.ndarray | None = None):
        if payload is not None:
            raise ValueError("the MuJoCo reference has no runtime payload: verify a --payload build against Pinocchio")
        return self._values(q, qd)

