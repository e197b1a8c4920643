"""Checks of a model that need a trace: what must hold for the functions to exist.

They sit beside validate.py (the checks of the file) rather than in it because they
evaluate the recursions, which are built on the model that validate.py checks.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from . import kinematics
from . import recursions as rec
from .catalog import TASK_AXES, GenerationOptions
from .errors import ModelError
from .model import Chain


def check_dynamics(chain: Chain, options: GenerationOptions, samples: int = 8) -> None:
    """What must hold for the functions to exist, from one trace evaluated at q = 0 and at
    ``samples`` seeded random poses (it depends on q):

    - every joint's ``D_i = S_iᵀ I^A_i S_i`` (eq. 37) is positive at every pose, else its body
      and everything it carries have no inertia about its axis and M is singular;
    - a floating base's articulated inertia ``I^A_0`` (its ``D``) is positive definite;
    - the task's compliance Ω (the selected block, in the task frame) is regular at some
      pose, else a task direction cannot be moved by the joints and every call returns 1."""
    q = ca.SX.sym("q", chain.nq)
    kin = kinematics.link_transforms(chain, q)
    art = rec.articulated_inertias(chain, kin)
    omega = _compliance(chain, kin, art, options)
    pivots = art.base.factor.pivots if art.base is not None else ca.SX(1.0)
    evaluate = ca.Function("check", [q], [ca.vertcat(*art.D), pivots, omega])
    reachable = False
    for joints, sample in _samples(chain, samples):
        D, base_pivots, omega_value = (np.array(x) for x in evaluate(sample))
        values = D.ravel()
        scale = max(float(np.nanmax(np.abs(values))), 1e-300)
        for link, value in zip(chain.links, values):
            if not value > 1e-12 * scale:
                raise ModelError(
                    f"joint '{link.joint}': D = S^T I^A S is {value:.3g} at q = {np.round(joints, 3).tolist()}: "
                    "the bodies it moves have no inertia about its axis, so the mass matrix is singular"
                )
        base_pivots = base_pivots.ravel()
        if not base_pivots.min() > 1e-12 * max(float(np.nanmax(np.abs(base_pivots))), 1e-300):
            raise ModelError(
                f"the floating base '{chain.base.joint}': its articulated inertia is not positive definite "
                f"at joint positions {np.round(joints, 3).tolist()} (the robot has no mass or no rotational inertia)"
            )
        eigenvalues = np.linalg.eigvalsh(omega_value)
        reachable = reachable or eigenvalues.min() > 1e-12 * max(float(np.abs(eigenvalues).max()), 1e-300)
    if not reachable and chain.tips:
        tasks = "; ".join(f"{','.join(task)} at '{tip.name}'" for task, tip in zip(options.tasks, chain.tips))
        raise ModelError(
            f"the task frames together ({tasks}; {options.frame} frame) are singular at every pose tried: the "
            f"joints cannot move them independently (two full frames on one body, or a frame too few joints "
            f"above another), so Lambda does not exist; choose task subsets with --task after each --tip (tasks that "
            f"fit: {suggested_tasks(chain, options.frame)}), fewer frames, or the damped functions (lambda_damped, "
            f"osc_damped)"
        )
    if not reachable:
        raise ModelError(
            f"the task {','.join(options.task)} at '{chain.tip}' ({options.frame} frame) is singular at every pose "
            f"tried: the joints cannot move the tip along some task axis, so Lambda does not exist; a task that "
            f"fits: {suggested_tasks(chain, options.frame)}"
        )


def suggested_tasks(chain: Chain, frame: str) -> str:
    """``--tip A --task ... --tip B --task ...`` (or ``--task ...`` for one frame): fitting_axes as options."""
    views = [chain.for_tip(k) for k in range(len(chain.tips))] if chain.tips else [chain]
    chosen = fitting_axes(chain, frame, views)
    if len(views) == 1:
        return f"--task {','.join(chosen[0])}"
    return " ".join(f"--tip {view.tip} --task {','.join(axes)}" for view, axes in zip(views, chosen))


def fitting_axes(chain: Chain, frame: str, views: "list[Chain] | None" = None) -> list[list[str]]:
    """A task per task frame (``views``: the chain seen from each) that the robot can follow:
    axes whose stacked Jacobian rows are independent at a random pose (seeded), at most one
    per velocity; positions first, for every frame in turn, then orientations where every
    frame gets the same ones (else a quadruped's feet would get orientations on two feet of
    four). A suggestion for a refusal, never a default."""
    import random

    views = views or [chain]
    q = ca.SX.sym("q", chain.nq)
    jacobian = ca.Function("J", [q], [ca.vertcat(*[kinematics.task_jacobian(view, kinematics.link_transforms(view, q), frame,
                                                                      list(range(6))) for view in views])])
    rng = random.Random(0)
    values = [rng.uniform(-1.0, 1.0) for _ in range(chain.nq)]
    if chain.base is not None:
        values[3:7] = [0.0, 0.0, 0.0, 1.0]
    J = np.array(jacobian(values))
    stacked = np.zeros((0, chain.nv))
    chosen: list[list[int]] = [[] for _ in views]
    for axes in (range(3), range(3, 6)):
        before = [list(c) for c in chosen], stacked
        for k in range(len(views)):
            for axis in axes:
                trial = np.vstack([stacked, J[6 * k + axis:6 * k + axis + 1]])
                scale = max(1.0, float(np.abs(trial).max()))
                if len(trial) <= chain.nv and np.linalg.matrix_rank(trial, tol=1e-9 * scale) == len(trial):
                    stacked = trial
                    chosen[k].append(axis)
        if axes[0] == 3 and len({tuple(c) for c in chosen}) > 1:
            chosen, stacked = before
    return [[TASK_AXES[a] for a in sorted(c)] for c in chosen]


def _compliance(chain: Chain, kin: kinematics.Kinematics, art: rec.ArticulatedBody, options: GenerationOptions) -> ca.SX:
    """The task's Ω (the selected block, in the task frame); with several task frames the
    stacked one."""
    if not chain.tips:
        R_tip = kinematics.tip_pose(chain, kin)[1] if options.frame == "world" else None
        rows = options.task_indices
        return rec.task_compliance(rec.compliance_sweep(chain, kin, art), options.frame, R_tip)[rows, rows]
    tasks = []
    for k, rows in enumerate(options.rows_per_tip):
        view = chain.for_tip(k)
        view_kin = kinematics.tip_kinematics(view, kin)
        R_tip = kinematics.tip_pose(view, view_kin)[1] if options.frame == "world" else None
        tasks.append((tuple(view.path), rec.task_map(view_kin, options.frame, rows, R_tip)))
    return rec.stacked_compliance(chain, kin, art, tasks)


def _samples(chain: Chain, count: int):
    """q = 0 and ``count`` seeded random poses within the limits, clipped to ±π (where a URDF
    writes none or ``lower="0" upper="0"``, ±π); a floating base at rest."""
    rng = np.random.default_rng(0)
    limited = [link.lower < link.upper for link in chain.links]
    lo = np.array([max(link.lower, -np.pi) if ok else -np.pi for link, ok in zip(chain.links, limited)])
    hi = np.array([min(link.upper, np.pi) if ok else np.pi for link, ok in zip(chain.links, limited)])
    base_q = [0.0] * 6 + [1.0] if chain.base is not None else []
    for joints in [np.zeros(chain.n)] + [rng.uniform(lo, hi) for _ in range(count)]:
        yield joints, np.concatenate([base_q, *[_coordinates(link, angle) for link, angle in zip(chain.links, joints)]])


def _coordinates(link, angle: float) -> list[float]:
    """A link's entries in q at ``angle``: a ball joint's first link the turn by ``angle`` about
    (1, 1, 1)/√3 as a quaternion, its other two none."""
    if link.kind != "ball":
        return [angle]
    if link.ball_axis:
        return []
    s = np.sin(angle / 2) / np.sqrt(3.0)
    return [s, s, s, np.cos(angle / 2)]
