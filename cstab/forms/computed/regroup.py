"""Regrouped inertial parameters: the same dynamics from fewer nonzero numbers, exactly.

Part of a body's inertia is carried along by its parent: for a revolute joint j about the
coordinate axis e_a of its own frame, a point mass at j's origin, a first moment along the
axis, and an inertia alpha (1 - e_a e_a^T) all have kinetic and potential energies that do
not depend on q_j or qd_j (rotation about e_a leaves them unchanged, and the terms in qd_j
cancel). Moved to the parent, expressed through the joint's placement, they give exactly the
same torques at every joint (Khalil & Kleinfinger's regrouping, 1987, here in Pinocchio's
frames). A body on the fixed base keeps only its inertia about the axis (its kinetic energy
is I_aa qd^2 / 2) and, where gravity is not along the axis, its first moment across it. Per
revolute body this zeroes the mass, the axial first moment and one inertia entry, so the
generated RNEA needs fewer operations. Regrouped numbers are no longer a physical body's, so
positive-definiteness is checked on the parameters before regrouping.
"""

from __future__ import annotations

import numpy as np

from .frames import Link, express

DIAGONAL = (4, 6, 9)  # indices of I_xx, I_yy, I_zz among the 10 dynamic parameters


def regroup(chain: tuple[Link, ...], parameters: np.ndarray, gravity: np.ndarray) -> np.ndarray:
    """(n, 10) parameters giving the same torques as `parameters`, with the movable parts of
    every revolute body moved into its parent (tips first, so they travel down the chain)."""
    out = np.array(parameters, dtype=float)
    for j in reversed(range(len(chain))):
        link = chain[j]
        if link.prismatic:
            continue
        piece = np.zeros(10)
        piece[0] = out[j, 0]
        axis = np.flatnonzero(link.axis)
        if len(axis) == 1:  # about a coordinate axis e_a: also h_a and alpha (1 - e_a e_a^T)
            a = int(axis[0])
            b, c = (a + 1) % 3, (a + 2) % 3
            piece[1 + a] = out[j, 1 + a]
            alpha = out[j, DIAGONAL[b]]
            piece[DIAGONAL[b]] = piece[DIAGONAL[c]] = alpha
        if link.parent < 0 and len(axis) == 1:  # on the fixed base only I_aa (and h, if gravity acts) act
            piece = out[j].copy()
            piece[DIAGONAL[a]] = 0.0
            along = link.rotation.T @ gravity
            if np.linalg.norm(np.delete(along, a)) > 0.0:
                piece[1 + b] = piece[1 + c] = 0.0
        out[j] -= piece
        if link.parent >= 0:
            out[link.parent] += express(piece, link.rotation, link.translation)
    return out
