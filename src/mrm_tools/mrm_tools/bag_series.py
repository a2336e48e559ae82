"""A recorded contract bag → :class:`~mrm_tools.series.RunSeries` (metrics, figures, reports).

Every topic is aligned on the ``joint_states`` stamps t_k (contract: all
messages of cycle k carry t_k); a topic that missed a cycle (real-time runs)
holds its previous value. The scenario, and from it the robot and the
inverse kinematics of the true intention, come from the bag's ``run_info``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import yaml

from mrm_common import topics as T
from mrm_common.bag.series import TopicSeries, read_series
from mrm_common.errors import BagError
from mrm_common.scenario import Scenario, scenario_from_dict
from mrm_tools.series import RunSeries
from mrm_control.estimator_factory import make_estimator
from mrm_description.robot_spec import load_robot


def _align(base_ns: np.ndarray, s: TopicSeries | None, field: str, width: int) -> np.ndarray:
    """Values of ``s.fields[field]`` held at each base stamp (NaN before the first message)."""
    out = np.full((len(base_ns), width), np.nan)
    if s is None or len(s) == 0:
        return out
    order = np.argsort(s.stamp_ns, kind="stable")
    stamps = s.stamp_ns[order]
    vals = np.asarray(s.fields[field], dtype=float)[order]
    if vals.ndim == 1:
        vals = vals[:, None]
    idx = np.searchsorted(stamps, base_ns, side="right") - 1
    ok = idx >= 0
    out[ok, : vals.shape[1]] = vals[idx[ok], :width]
    return out


def run_info_of(series: dict[str, TopicSeries]) -> dict:
    """The bag's run_info mapping ({} if it has none)."""
    s = series.get(T.RUN_INFO.name)
    if s is None or not s.values:
        return {}
    return yaml.safe_load(s.values[-1]) or {}


def scenario_of(info: dict) -> Scenario | None:
    """The scenario stored in run_info, re-validated (None if absent)."""
    if not info.get("scenario"):
        return None
    return scenario_from_dict(info["scenario"])


def series_from_bag(path: Path | str, label: str | None = None, true_intention: bool = True) -> RunSeries:
    """Read a contract bag into a RunSeries.

    Args:
        path: bag directory (or .mcap file).
        label: legend/table label; default ``<scenario>/<controller>`` from run_info.
        true_intention: compute ξ⁻¹(z_Hd) from ``human/intention_true`` (needs run_info).

    Raises:
        BagError: the bag has no ``joint_states``.
    """
    ser = read_series(path)
    ns = T.namespace_of(ser)  # a bag of a graph in another namespace: its topics under the default names
    ser = {T.default_name(k, ns): v for k, v in ser.items()}
    js = ser.get(T.JOINT_STATES.name)
    if js is None or len(js) == 0:
        raise BagError(f"{path}: no {T.JOINT_STATES.name} messages; not an mrm run bag")
    info = run_info_of(ser)
    sc = scenario_of(info)
    base, first = np.unique(js.stamp_ns, return_index=True)
    n = js.fields["position"].shape[1]
    q = js.fields["position"][first]
    dq = js.fields["velocity"][first]
    tau_s = js.fields["effort"][first]
    q_hat = _align(base, ser.get(T.INTENTION.name), "positions", n)
    # Evaluation uses the true human force where the emulation recorded it (human/force_true);
    # the measured wrench carries sensor noise (0.02 N per axis) that alone moves "|f| ≤ 0.1 N".
    true_force = ser.get(T.HUMAN_FORCE_TRUE.name)
    force_source = "true" if true_force is not None and len(true_force) else "measured"
    force = _align(base, true_force if force_source == "true" else ser.get(T.WRENCH.name), "force", 3)
    estimated = sc is not None and sc["human"]["force_source"] == "estimated" and force_source == "true"
    force_estimate = _align(base, ser.get(T.WRENCH.name), "force", 3) if estimated else None
    z_true = _align(base, ser.get(T.HUMAN_INTENTION_TRUE.name), "point", 3)
    z_hat = _align(base, ser.get(T.INTENTION_CARTESIAN.name), "point", 3)
    effort = np.column_stack([
        _align(base, ser.get(T.EFFORT_COMMAND.for_joint(i).name), "effort", 1)[:, 0] for i in range(1, n + 1)
    ])
    weights = []
    for i in range(1, n + 1):
        c = ser.get(T.CRITIC.for_joint(i).name)
        if c is not None and len(c):
            # Float64MultiArray has no header: its stamp is the log time, which is the receive
            # time in a graph bag. The player publishes one critic per effort_command, in order,
            # so the n-th critic belongs to the n-th command's cycle.
            cmd = ser.get(T.EFFORT_COMMAND.for_joint(i).name)
            if cmd is not None and len(cmd) == len(c):
                c.stamp_ns = cmd.stamp_ns
            w = _align(base, c, "data", c.fields["data"].shape[1])[:, :-2]   # drop cost, residual
            weights.append(w)
    gear = np.ones(n)
    q_true = None
    if sc is not None:
        robot = load_robot(sc.robot_path)
        gear = np.array([m.gear_ratio for m in robot.modules], dtype=float)
        if true_intention and np.isfinite(z_true).all():
            ik = make_estimator(sc, robot).inverse_kinematics
            q_true = np.zeros_like(q)
            guess = q[0]
            for k in range(len(base)):
                guess = q_true[k] = ik(z_true[k], guess)
    # Cycles before the first intention/command (start-up of a graph) are dropped.
    valid = np.isfinite(q_hat).all(axis=1) & np.isfinite(effort).all(axis=1)
    start = int(np.argmax(valid)) if valid.any() else 0
    sl = slice(start, None)
    t = (base - base[0]) * 1e-9
    return RunSeries(
        label=label or (f"{sc.name}/{sc['controller']['name']}" if sc else Path(path).name),
        t=t[sl], q=q[sl], dq=dq[sl], q_hat=q_hat[sl], effort=effort[sl], tau_s=tau_s[sl], force=force[sl],
        gear_ratio=gear, q_true=None if q_true is None else q_true[sl], z_hat=z_hat[sl], z_true=z_true[sl],
        weights=[w[sl] for w in weights], settle_s=sc["settle_s"] if sc else 0.0,
        force_estimate=None if force_estimate is None else force_estimate[sl],
        meta={"mode": info.get("mode"), "bag": str(path), "force_source": force_source, "controller": sc["controller"]["name"] if sc else None,
              "scenario": sc.name if sc else None},
    )
