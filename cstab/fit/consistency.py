"""Physically consistent inertial parameters: the pseudo-inertia matrix and its log-Cholesky map.

A body's 10 dynamic parameters (Pinocchio's order: m, m c_x, m c_y, m c_z, I_xx, I_xy, I_yy,
I_xz, I_yz, I_zz, the rotational inertia about the body frame's origin) belong to a real
density exactly when the pseudo-inertia matrix

    J = [[Sigma, h], [h^T, m]],  Sigma = tr(I)/2 * 1 - I,  h = m c

is positive definite (Wensing, Kim & Slotine 2017): m > 0, I positive definite and the
triangle inequalities. Writing J = U U^T with U upper triangular and a positive diagonal
exp(theta) (Rucker & Wensing 2022) gives 10 unconstrained numbers theta per body, so a fit
over theta stays physically consistent by construction, and so does the mass matrix.
"""

from __future__ import annotations

import numpy as np

PER_BODY = 10
_UPPER = [(0, 1), (1, 2), (0, 2), (0, 3), (1, 3), (2, 3)]  # U's off-diagonal entries, by theta[4:]


def pseudo_inertia(pi: np.ndarray) -> np.ndarray:
    """(4, 4) J of one body's 10 dynamic parameters."""
    m, h = pi[0], np.asarray(pi[1:4])
    xx, xy, yy, xz, yz, zz = pi[4:10]
    inertia = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
    out = np.zeros((4, 4))
    out[:3, :3] = 0.5 * np.trace(inertia) * np.eye(3) - inertia
    out[:3, 3] = out[3, :3] = h
    out[3, 3] = m
    return out


def from_pseudo_inertia(J: np.ndarray) -> np.ndarray:
    """The 10 dynamic parameters of a pseudo-inertia J."""
    sigma = J[:3, :3]
    inertia = np.trace(sigma) * np.eye(3) - sigma
    return np.array([J[3, 3], *J[:3, 3], inertia[0, 0], inertia[0, 1], inertia[1, 1], inertia[0, 2],
                     inertia[1, 2], inertia[2, 2]])


def consistent(pi: np.ndarray, margin: float = 0.0) -> bool:
    """Is J positive definite (smallest eigenvalue above `margin` times the largest)?"""
    eig = np.linalg.eigvalsh(pseudo_inertia(pi))
    return bool(eig[0] > margin * max(eig[-1], 0.0))


def to_theta(pi: np.ndarray) -> np.ndarray:
    """The log-Cholesky parameters of a consistent body (J = U U^T, U upper triangular)."""
    J = pseudo_inertia(pi)
    flip = np.eye(4)[::-1]
    lower = np.linalg.cholesky(flip @ J @ flip)  # flip J flip = L L^T, so J = (flip L flip)(flip L flip)^T
    U = flip @ lower @ flip
    return np.concatenate([np.log(np.diag(U)), [U[i, j] for i, j in _UPPER]])


def _cholesky_factor(theta: np.ndarray) -> np.ndarray:
    """U (4, 4), upper triangular with diagonal exp(theta[:4]) and theta[4:] above it."""
    U = np.diag(np.exp(theta[:4]))
    for value, (i, j) in zip(theta[4:], _UPPER):
        U[i, j] = value
    return U


def from_theta(theta: np.ndarray) -> np.ndarray:
    """The 10 dynamic parameters of log-Cholesky parameters theta (always consistent)."""
    U = _cholesky_factor(theta)
    return from_pseudo_inertia(U @ U.T)


def jacobian(theta: np.ndarray) -> np.ndarray:
    """(10, 10) d pi / d theta, analytic: J = U U^T is bilinear in U, U linear in theta but the diagonal."""
    U = _cholesky_factor(theta)
    out = np.empty((PER_BODY, PER_BODY))
    for k in range(PER_BODY):
        dU = np.zeros((4, 4))
        if k < 4:
            dU[k, k] = U[k, k]
        else:
            dU[_UPPER[k - 4]] = 1.0
        out[:, k] = from_pseudo_inertia(dU @ U.T + U @ dU.T)  # linear in J, so it maps dJ too
    return out


def nearest_consistent(pi: np.ndarray, floor: float = 1e-9) -> np.ndarray:
    """pi with J's eigenvalues raised to at least `floor` times the largest (a prior that is
    not quite consistent, such as a URDF's rounded zero inertia, becomes a nearby one that is)."""
    J = pseudo_inertia(pi)
    w, v = np.linalg.eigh(J)
    w = np.maximum(w, floor * max(w[-1], 1e-12))
    return from_pseudo_inertia((v * w) @ v.T)
