"""The record of an identification (`cstab fit`): what was fitted, from which data, how well it predicts.

Every form made from a fitted robot carries it (form.Provenance), writes it to HDF5 (the
`fit` group) and shows it in `inspect`, beside the form's certified approximation error.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .friction import Friction


@dataclass(frozen=True)
class Identification:
    """What a fit found and how well it predicts, stored with every form made from it."""

    prior: dict  # the prior robot: argument and options, to rebuild it (load_fitted)
    prior_sha256: str
    parameters: np.ndarray  # (n, 10) fitted dynamic parameters per body, Pinocchio's order
    friction: Friction | None  # None: a payload fit of an arm without fitted friction
    log: str  # the log file
    filtering: str
    holdout: float
    rows: dict  # {"train": N1, "held_out": N2}
    rms: dict  # per joint [N·m or N]: fit on train and held_out; prior (URDF) and least squares on held_out
    base_parameters: int
    condition: float
    unexcited: list  # directions the data hardly excite, each "body: parameters"
    payload: dict | None = None  # a payload fit (fit --payload): frame, mass, com, inertia, uncertainty

    def summary(self) -> dict:
        out = {"prior": self.prior, "prior_sha256": self.prior_sha256, "log": self.log, "filtering": self.filtering,
               "holdout": self.holdout, "rows": self.rows, "rms": self.rms, "base_parameters": self.base_parameters,
               "condition": self.condition, "unexcited": self.unexcited,
               "parameters": [[float(x) for x in body] for body in self.parameters]}
        if self.friction is not None:  # a payload fit holds the arm as it is: with or without friction
            out["friction"] = {"viscous": self.friction.viscous.tolist(), "coulomb": self.friction.coulomb.tolist(),
                               "offset": self.friction.offset.tolist(), "smoothing": self.friction.smoothing.tolist()}
        if self.payload is not None:
            out["payload"] = self.payload
        return out
