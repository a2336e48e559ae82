"""Critic weights on disk (.npz), one file for the whole chain so weights carry across runs.

Layout: for each joint i the arrays ``joint_<i>/weights`` (float64), ``joint_<i>/labels``
(block names), ``joint_<i>/sizes`` (block sizes) and ``joint_<i>/meta`` (a 1-element
string array: controller name and the feature scaling it was learned with). Saving a joint
replaces only that joint's entries; the write is atomic (temporary file + rename).
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np

from mrm_common.errors import ConfigError


class WeightsFileError(ConfigError):
    """A critic-weights file is missing, unreadable or does not fit the controller."""


def save_joint_weights(path: Path | str, joint_index: int, weights: list[float],
                       labels: tuple[tuple[str, int], ...], meta: str) -> None:
    """Write (or update) joint ``joint_index``'s weights in ``path`` (.npz)."""
    path = Path(path)
    arrays: dict[str, np.ndarray] = {}
    if path.is_file():
        try:
            with np.load(path, allow_pickle=False) as old:
                arrays = {k: old[k] for k in old.files}
        except (OSError, ValueError) as exc:
            raise WeightsFileError("weights_file", f"cannot read existing {path}: {exc}") from exc
    key = f"joint_{joint_index}"
    arrays[f"{key}/weights"] = np.asarray(weights, dtype=float)
    arrays[f"{key}/labels"] = np.asarray([name for name, _ in labels], dtype=str)
    arrays[f"{key}/sizes"] = np.asarray([size for _, size in labels], dtype=np.int64)
    arrays[f"{key}/meta"] = np.asarray([meta], dtype=str)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=path.name, suffix=".tmp.npz", dir=path.parent)
    os.close(fd)
    try:
        np.savez(tmp, allow_pickle=False, **arrays)   # numeric and str arrays only (read back without pickle)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def load_joint_weights(path: Path | str, joint_index: int, expected_size: int, meta: str) -> list[float]:
    """Read joint ``joint_index``'s weights from ``path``.

    Raises:
        WeightsFileError: file missing/unreadable, joint absent, wrong size, non-finite
            values, or learned with another controller / feature scaling (``meta`` differs).
    """
    path = Path(path)
    key = f"joint_{joint_index}"
    try:
        with np.load(path, allow_pickle=False) as data:
            if f"{key}/weights" not in data.files:
                raise WeightsFileError("weights_file", f"{path} has no weights for {key}")
            w = np.asarray(data[f"{key}/weights"], dtype=float)
            stored_meta = str(data[f"{key}/meta"][0]) if f"{key}/meta" in data.files else ""
    except FileNotFoundError as exc:
        raise WeightsFileError("weights_file", f"{path} not found") from exc
    except (OSError, ValueError) as exc:
        raise WeightsFileError("weights_file", f"cannot read {path}: {exc}") from exc
    if w.shape != (expected_size,):
        raise WeightsFileError("weights_file", f"{path} {key}: {w.size} weights, this controller needs {expected_size}")
    if not np.all(np.isfinite(w)):
        raise WeightsFileError("weights_file", f"{path} {key}: non-finite weights")
    if stored_meta != meta:
        raise WeightsFileError("weights_file", f"{path} {key}: learned as {stored_meta!r}, this player is {meta!r}")
    return [float(x) for x in w]
