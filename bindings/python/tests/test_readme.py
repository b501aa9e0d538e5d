"""The README's Python example runs as written."""

import contextlib
import io
import re

from conftest import REPO


def test_readme_example_runs():
    text = (REPO / "README.md").read_text()
    m = re.search(r"<!-- python-example:[^>]*-->\s*```python\n(.*?)```", text, re.S)
    assert m, "README has no marked Python example"
    code = m.group(1)
    assert len(code.strip().splitlines()) <= 12
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        exec(compile(code, "README.md", "exec"), {})
    lines = buf.getvalue().splitlines()
    assert lines[0].startswith("False Violation(index=1") and "R-POWER-ON-DIR-OFF" in lines[0]
    assert lines[1].startswith("Insert `selector(direction_selector, OFF)`")
    assert lines[2].startswith("safe ")
