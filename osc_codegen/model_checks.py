"""Checks of a model that need a trace: what must hold for the functions to exist.

They sit beside validate.py (the checks of the file) rather than in it because they
evaluate the recursions, which are built on the model that validate.py checks.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from . import recursions as rec
from .catalog import GenerationOptions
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
    kin = rec.link_transforms(chain, q)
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
            f"above another), so Lambda does not exist; choose task subsets with --task after each --tip, fewer "
            f"frames, or the damped functions (lambda_damped, osc_damped)"
        )
    if not reachable:
        raise ModelError(
            f"the task {','.join(options.task)} at '{chain.tip}' ({options.frame} frame) is singular at every pose "
            f"tried: the joints cannot move the tip along some task axis, so Lambda does not exist; choose other "
            f"axes with --task"
        )


def _compliance(chain: Chain, kin: rec.Kinematics, art: rec.ArticulatedBody, options: GenerationOptions) -> ca.SX:
    """The task's Ω (the selected block, in the task frame); with several task frames the
    stacked one."""
    if not chain.tips:
        R_tip = rec.tip_pose(chain, kin)[1] if options.frame == "world" else None
        rows = options.task_indices
        return rec.task_compliance(rec.compliance_sweep(chain, kin, art), options.frame, R_tip)[rows, rows]
    tasks = []
    for k, rows in enumerate(options.rows_per_tip):
        view = chain.for_tip(k)
        view_kin = rec.tip_kinematics(view, kin)
        R_tip = rec.tip_pose(view, view_kin)[1] if options.frame == "world" else None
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
        yield joints, np.concatenate([base_q, joints])
