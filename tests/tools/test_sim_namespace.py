"""``mrm sim --namespace``: the bag holds the run's topics in that namespace, and reads back into the
same metrics as a default-namespace bag of the same run."""

from __future__ import annotations

import numpy as np

from mrm_common import topics as T
from mrm_common.bag.series import read_series
from mrm_common.ros.scenario_select import node_scenario
from mrm_tools.bag_series import series_from_bag
from mrm_tools.lockstep import build, run_scenario
from mrm_tools.metrics import compute_metrics
from mrm_tools.sim_recorder import SimRecorder


def _record(tmp_path, ns: str | None):
    sc = node_scenario("nominal", "pd", duration=0.4)
    components = build(sc)
    path = tmp_path / (ns or "default").strip("/")
    rec = SimRecorder(path, sc, components, namespace=ns or T.NAMESPACE)
    try:
        run_scenario(sc, observer=rec, components=components)
    finally:
        rec.close()
    return path


def test_namespaced_sim_bag(tmp_path):
    moved, default = _record(tmp_path, "/arm_x"), _record(tmp_path, None)
    names = set(read_series(moved))
    expected = {t.name for t in T.contract_topics(2, lockstep=True, namespace="/arm_x")}
    assert names == {n for n in expected if not n.endswith("/critic")}  # pd has no critic
    assert not any(n.startswith(T.NAMESPACE + "/") for n in names)
    a, b = compute_metrics(series_from_bag(moved)), compute_metrics(series_from_bag(default))
    for key in ("track_rms_mrad", "true_rms_mrad", "force_rms_n", "chattering_nm_per_s"):
        np.testing.assert_allclose(a[key], b[key], rtol=1e-12, err_msg=key)
