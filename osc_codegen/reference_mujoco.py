"""MuJoCo's numbers for the same quantities, for a package generated from an MJCF file.

The joint-space quantities come from MuJoCo's own functions on the compiled model:
M by ``mj_fullM``, the task Jacobian by ``mj_jac`` at the task point, J̇ q̇ by
``mj_jacDot``, ``h = C q̇ + g`` and ``g`` by MuJoCo's ``qfrc_bias`` (``mj_rne`` at zero
acceleration); the operational-space ones are then formed as for Pinocchio
(reference.assemble). Joints the package keeps locked are held at their values with
zero velocity, and their rows and columns are left out.

Coordinates: a hinge or slide is MuJoCo's ``qpos`` itself; a ball joint's quaternion is
MuJoCo's reordered (``[qw qx qy qz]`` against ``[qx qy qz qw]``), its velocity the same. A free joint's ``qpos`` is
``[x y z qw qx qy qz]`` and its ``qvel`` ``[v_world, ω_body]``, against the package's
``[x y z qx qy qz qw]`` and ``[v_body, ω_body]``: with ``q̇_mj = T q̇``,
``T = diag(R, 1, …)``, ``M = Tᵀ M_mj T``, ``h = Tᵀ (h_mj + M_mj Ṫ q̇)``,
``J = J_mj T`` and ``J̇ q̇ = J̇_mj T q̇ + J_mj Ṫ q̇``, where ``Ṫ q̇ = [R (ω × v); 0]``.
"""

from __future__ import annotations

import numpy as np

from .arith import rotation_rpy
from .mjcf import BALL, FREE, HINGE, SLIDE, dofs, joint_name_of, mujoco_warnings
from .reference import Reference


class MujocoReference(Reference):
    """MuJoCo evaluated on the compiled model of the file a package was generated from."""

    def __init__(self, robot, options):
        import mujoco

        super().__init__(*Reference.arguments(robot, options), contact_rows=tuple(options.contact_rows))
        self._mj = mujoco
        self.m = robot.mujoco.mujoco_model
        self.path = robot.spec.urdf
        self.d = mujoco.MjData(self.m)
        self.m.opt.gravity[:] = robot.chain.gravity
        self.world = options.frame == "world"
        joint_id = {joint_name_of(self.m, j): j for j in range(self.m.njnt)}
        for name, value in robot.spec.armature:
            self.m.dof_armature[self.m.jnt_dofadr[joint_id[name]]] = value
        moving = ((robot.chain.base.joint,) if robot.chain.base is not None else ()) + tuple(robot.chain.joints)
        self._free = [joint_id[name] for name in moving]
        self._dofs = np.concatenate([np.arange(self.m.jnt_dofadr[j],
                                               self.m.jnt_dofadr[j] + dofs(int(self.m.jnt_type[j])))
                                     for j in self._free]).astype(int)
        self._qpos0 = self._locked_qpos(dict(robot.chain.locked), joint_id)
        self._points = [self._task_point(tip, offset, mujoco) for tip, offset in robot.spec.tips]

    def _locked_qpos(self, locked: dict[str, object], joint_id: dict[str, int]) -> np.ndarray:
        """MuJoCo's qpos with every locked hinge and slide at its value, a locked ball or free
        joint where the file draws it (qpos0, as the package welds it)."""
        qpos = np.array(self.m.qpos0, dtype=float)
        for name, j in joint_id.items():
            if int(self.m.jnt_type[j]) in (HINGE, SLIDE) and name in locked:
                qpos[self.m.jnt_qposadr[j]] = float(locked[name])
        return qpos

    def _task_point(self, tip: str, tip_offset: tuple[float, ...], mujoco):
        """Where task frame ``tip`` is in MuJoCo: ``(site, body, R, p)``, the site (-1: none) or
        body that carries it and the frame's placement in that site's or body's frame."""
        site = mujoco.mj_name2id(self.m, mujoco.mjtObj.mjOBJ_SITE, tip)
        body = mujoco.mj_name2id(self.m, mujoco.mjtObj.mjOBJ_BODY, tip)
        if site < 0 and body < 0:
            raise ValueError(f"tip '{tip}' is neither a MuJoCo site nor a body")
        R, p = np.eye(3), np.zeros(3)
        if tip_offset:
            x, y, z, roll, pitch, yaw = tip_offset
            R, p = np.array(rotation_rpy(roll, pitch, yaw)), np.array([x, y, z])
        return int(site), (int(self.m.site_bodyid[site]) if site >= 0 else int(body)), R, p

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
            elif kind == BALL:  # MuJoCo's w x y z; the angular velocity in the child's axes, as the package's
                qx, qy, qz, qw = q[k:k + 4]
                qpos[adr:adr + 4] = [qw, qx, qy, qz]
                k, v = k + 4, v + 3
            else:
                qpos[adr] = q[k]
                k, v = k + 1, v + 1
        qvel[self._dofs] = T @ qd
        return qpos, qvel, T, Tdot_qd

    def joint_space(self, q: np.ndarray, qd: np.ndarray):
        with mujoco_warnings(self.path, "MuJoCo"):
            return self._joint_space(q, qd)

    def _joint_space(self, q: np.ndarray, qd: np.ndarray):
        mj, m, d, moving = self._mj, self.m, self.d, self._dofs
        qpos, qvel, T, Tdot_qd = self._state(q, qd)
        d.qpos[:], d.qvel[:] = qpos, 0.0
        mj.mj_forward(m, d)
        g = T.T @ d.qfrc_bias[moving]
        d.qvel[:] = qvel
        mj.mj_forward(m, d)
        full = np.zeros((m.nv, m.nv))
        mj.mj_fullM(m, d, full)
        M_mj = full[np.ix_(moving, moving)]
        h = T.T @ (d.qfrc_bias[moving] + M_mj @ Tdot_qd)
        Js, biases, positions, rotations = [], [], [], []
        for point, rows in zip(self._points, self.rows_per_frame):
            J, bias, frame_R, frame_p = self._task_rows(point, qd, T, Tdot_qd)
            Js.append(J[rows])
            biases.append(bias[rows])
            positions.append(frame_p)
            rotations.append(frame_R)
        if not self.several:
            return Js[0], T.T @ M_mj @ T, biases[0], h, g, positions[0], rotations[0]
        return (np.vstack(Js), T.T @ M_mj @ T, np.concatenate(biases), h, g, np.stack(positions, axis=-1),
                np.stack(rotations, axis=-1))

    def _task_rows(self, point, qd: np.ndarray, T: np.ndarray, Tdot_qd: np.ndarray):
        """One task frame's 6 × nv Jacobian and bias acceleration J̇ q̇ in the task frame, and
        its rotation and origin, after mj_forward."""
        mj, m, d, moving = self._mj, self.m, self.d, self._dofs
        frame_R, frame_p = self._frame(point)
        jacp, jacr, dotp, dotr = (np.zeros((3, m.nv)) for _ in range(4))
        mj.mj_jac(m, d, jacp, jacr, frame_p, point[1])
        mj.mj_jacDot(m, d, dotp, dotr, frame_p, point[1])
        J_mj, Jdot_mj = np.vstack([jacp, jacr])[:, moving], np.vstack([dotp, dotr])[:, moving]
        J = J_mj @ T
        bias = Jdot_mj @ (T @ qd) + J_mj @ Tdot_qd
        if not self.world:  # the task frame's own axes: J = R̂ᵀ J_w, and d/dt(R̂ᵀ) J_w q̇ = −R̂ᵀ (ω × ·)
            velocity = J @ qd
            omega = velocity[3:]
            bias = bias - np.concatenate([np.cross(omega, velocity[:3]), np.zeros(3)])
            rotate = np.kron(np.eye(2), frame_R.T)
            J, bias = rotate @ J, rotate @ bias
        return J, bias, frame_R, frame_p

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        return self.joint_space(q, np.zeros(len(self._dofs)))[0]

    def _frame(self, point):
        """A task frame's rotation (root ← frame) and origin in the world, after mj_forward."""
        site, body, R_offset, p_offset = point
        d = self.d
        if site >= 0:
            R, p = d.site_xmat[site].reshape(3, 3), d.site_xpos[site]
        else:
            R, p = d.xmat[body].reshape(3, 3), d.xpos[body]
        return R @ R_offset, p + R @ p_offset

    def values(self, q: np.ndarray, qd: np.ndarray, payload: np.ndarray | None = None):
        if payload is not None:
            raise ValueError("the MuJoCo reference has no runtime payload: verify a --payload build against Pinocchio")
        return self._values(q, qd)

