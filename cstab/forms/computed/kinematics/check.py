"""The build's check of the kinematics against Pinocchio: every part, frame and real type at seeded states.

As verify.py checks every dynamics bound against rnea where a form is built, every frame's pose
(forwardKinematics + updateFramePlacements), world-aligned Jacobian (computeJointJacobians +
getFrameJacobian(LOCAL_WORLD_ALIGNED)) and J̇ q̇ (forwardKinematics(q, v, 0) +
getFrameClassicalAcceleration(LOCAL_WORLD_ALIGNED)) is evaluated as each header computes it
(float, double, fixed32 where it has a plan) at seeded states within the ranges and velocity
bounds, and a miss of its derived bound is an internal error (RefutedBound), never a header.
"""

from __future__ import annotations

import numpy as np

from ....errors import RefutedBound
from ....model.sampling import sample_states
from ...parts import FRAME_PARTS

SAMPLES = 16  # seeded states per build
SEED = 33
SLACK = 1e-13  # Pinocchio's own float64 rounding, relative to the part's largest value (and 1)


def reference(robot, frame: str, q: np.ndarray, qd: np.ndarray) -> dict[str, np.ndarray]:
    """Pinocchio's pose (N, 4, 4), LOCAL_WORLD_ALIGNED Jacobian (N, 6, n) and classical J̇ q̇ (N, 6)."""
    import pinocchio as pin

    model = robot.model
    data = model.createData()
    fid = model.getFrameId(frame)
    out: dict[str, list] = {part: [] for part in FRAME_PARTS}
    for config, v in zip(robot.configuration(q).T, qd):
        config = np.ascontiguousarray(config)
        pin.forwardKinematics(model, data, config)
        pin.updateFramePlacements(model, data)
        out["pose"].append(data.oMf[fid].homogeneous.copy())
        pin.computeJointJacobians(model, data, config)
        out["jacobian"].append(np.reshape(pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED), (6, model.nv)))
        pin.forwardKinematics(model, data, config, v, np.zeros(model.nv))
        out["jacobian_dot_qd"].append(
            pin.getFrameClassicalAcceleration(model, data, fid, pin.LOCAL_WORLD_ALIGNED).vector.copy())
    return {part: np.array(values) for part, values in out.items()}


def check(robot, kin, samples: int = SAMPLES, seed: int = SEED) -> dict[str, dict[str, float]]:
    """Frame -> part -> the largest |header's output - Pinocchio's| measured (double), after checking
    every output in every real type against its derived bound; RefutedBound on a miss."""
    q, qd, _ = sample_states(robot, samples, seed)
    measured: dict[str, dict[str, float]] = {}
    for f, fk in enumerate(kin.frames):
        truth = reference(robot, fk.frame.name, q, qd)
        measured[fk.frame.name] = {}
        for part in fk.programs:
            slack = SLACK * (np.abs(truth[part]).max() + 1.0)
            for real in ("double", "float", "fixed32"):
                if real == "fixed32" and part not in fk.fixed:
                    continue
                got = kin.evaluate(f, part, q, qd, real)
                miss = np.abs(got - truth[part]).reshape(len(q), -1).max(axis=0)
                bound = fk.certified(part, real)
                if np.any(miss > bound + slack):
                    k = int(np.argmax(miss - bound))
                    raise RefutedBound(f"frame {fk.frame.name}'s {part} in {real} misses output {k} by "
                                       f"{miss[k]:.3g}, over its bound {bound[k]:.3g}")
                if real == "double":
                    measured[fk.frame.name][part] = float(miss.max())
    return measured
