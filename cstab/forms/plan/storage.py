"""The storage types of a plan's coefficient values: int16 with a scale, float16, float32, float64."""

from __future__ import annotations

import numpy as np

STORAGE = ("int16", "float16", "float32", "float64")
STORAGE_BYTES = {"int16": 2, "float16": 2, "float32": 4, "float64": 8}


def quantize(values: np.ndarray, storage: str) -> tuple[np.ndarray, float]:
    """(values as stored, then read back as float64; scale for int16, else 1)."""
    if storage == "int16":
        peak = float(np.abs(values).max()) if values.size else 0.0
        scale = peak / 32767 if peak > 0 else 1.0
        return np.round(values / scale).astype(np.int16).astype(np.float64) * scale, scale
    return values.astype(storage).astype(np.float64), 1.0
