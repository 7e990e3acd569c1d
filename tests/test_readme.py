"""The README's Python example runs, and its shapes are what its comments say."""

from __future__ import annotations

import re
from pathlib import Path

README = Path(__file__).resolve().parent.parent / "README.md"


def test_readme_python_example_runs():
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), re.S)
    assert blocks
    scope: dict = {}
    exec(compile(blocks[0], "README.md", "exec"), scope)  # noqa: S102 - our own documentation
    assert scope["J"].Jq.shape == (2, 3, 5) and scope["J"].Jx.shape == (2, 3, 3)
    assert scope["e"].tau.shape == (2, 3) and scope["legs"].ok.all()
