"""The README's Python example runs, is the documentation's quickstart, and gives what its comments say.

(The README's reference tables moved into docs/; tests/test_docs.py checks what they state.)
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

README = Path(__file__).resolve().parent.parent / "README.md"
QUICKSTART = README.parent / "docs" / "examples" / "quickstart.py"


def test_readme_python_example_runs(tmp_path, monkeypatch, capsys):
    pandas = pytest.importorskip("pandas")
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(encoding="utf-8"), re.S)
    assert blocks and blocks[0] == QUICKSTART.read_text(encoding="utf-8")
    assert len(blocks[0].strip().splitlines()) <= 10
    monkeypatch.chdir(tmp_path)
    scope: dict = {}
    exec(compile(blocks[0], "README.md", "exec"), scope)  # noqa: S102 - our own documentation
    study, frame = scope["study"], scope["frame"]
    assert study.names == ("3-RRR", "1-DOKR", "2-DOKR", "3-DOKR")
    assert all(len(res.poses) == 41 for res in study.variants)
    out = tmp_path / "results" / "short"
    assert sorted(p.name for p in out.iterdir()) == ["summary.json", "trajectory.csv"]
    pandas.testing.assert_frame_equal(frame, pandas.read_csv(out / "trajectory.csv"), check_exact=True)
    printed = capsys.readouterr().out
    for res in study.variants:  # each printed peak is the largest torque norm along the line
        peak = np.nanmax(np.linalg.norm(res.efforts.tau, axis=-1))
        assert f"{res.variant.name}: peak |tau| {peak:.1f} N·m" in printed
