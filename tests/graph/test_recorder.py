"""The recorder finalises its bag on SIGINT and on SIGTERM (metadata.yaml written, messages kept)."""

from __future__ import annotations

import yaml

from graph_support import run_probe


def test_recorder_finalises_on_sigint_and_sigterm(tmp_path):
    r = run_probe("recorder_signal", str(tmp_path), timeout=120)
    for sig in ("SIGINT", "SIGTERM"):
        assert r[sig]["code"] == 0, r
        assert r[sig]["metadata"] and r[sig]["finalised_line"], r
        meta = yaml.safe_load((tmp_path / f"bag_{sig}" / "metadata.yaml").read_text())
        counts = {t["topic_metadata"]["name"]: t["message_count"]
                  for t in meta["rosbag2_bagfile_information"]["topics_with_message_count"]}
        assert counts["/mrm/run_info"] == 1, counts  # the latched run_info was recorded
        assert counts["/diagnostics"] >= 1, counts  # its own diagnostics
