"""docs/contract.md, the interface contract the code cites, names every contract topic with its type."""

from __future__ import annotations

from pathlib import Path

from mrm_common import topics as T

DOC = Path(__file__).resolve().parents[2] / "docs" / "contract.md"


def test_every_topic_of_topics_py_is_in_the_contract_with_its_type():
    text = DOC.read_text()
    assert text.startswith("# mrm interface contract (v4)")
    for t in T.contract_topics(1):
        name = t.relative.replace("joint_1/", "joint_<i>/")
        row = [line for line in text.splitlines() if line.startswith(f"| `{name}` |")]
        assert row, f"{name} missing from docs/contract.md"
        pkg, _, typ = t.msgtype.split("/")
        assert f"{pkg}/{typ}" in row[0], (name, row[0])


def test_the_code_cites_the_contract_in_docs():
    assert "docs/contract.md" in (T.__doc__ or "")
    src = Path(__file__).resolve().parents[2] / "src"
    stale = [str(p) for p in src.rglob("*.py") if "shared/design/contract" in p.read_text()]
    assert not stale, stale
