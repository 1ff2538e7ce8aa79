"""The README's example runs as written (with fewer learning iterations)."""

import re
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def test_readme_example_runs():
    code = re.findall(r"```python\n(.*?)```", README.read_text(), re.S)[0]
    assert "iterations=20)" in code
    namespace = {}
    exec(code.replace("iterations=20)", "iterations=3, progress=False)").replace("print(", "str("), namespace)
    assert namespace["err"].pose_mean < 1e-3  # sub-millimetre after learning
