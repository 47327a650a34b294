"""The README's Python quick start runs as written and does what it says: HCA pulls the reference
onto the human clock (encoders at zero act as a constant robot error, so a finite offset
k_r e_r / k_h remains, as in the C++ quick-start test)."""

import contextlib
import io
import re

from conftest import REPO


def quickstart_block():
    text = (REPO / "README.md").read_text()
    m = re.search(r"<!-- python-quickstart:[^>]*-->\s*```python\n(.*?)```", text, re.S)
    assert m, "README.md: the python-quickstart block is missing"
    return m.group(1)


def test_readme_quickstart_runs():
    code = quickstart_block()
    assert len(code.strip().splitlines()) <= 15  # "a dozen lines"
    out = io.StringIO()
    scope = {}
    with contextlib.redirect_stdout(out):
        exec(compile(code, "README.md python quick start", "exec"), scope)
    m = re.fullmatch(r"e_h = ([+-][0-9.]+) cycle after 10 s\n", out.getvalue())
    assert m, out.getvalue()
    assert abs(float(m.group(1))) < 0.06
    assert scope["q_ref"].shape == (6,)
