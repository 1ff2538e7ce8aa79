"""The reports leave matplotlib's backend to the caller (a notebook keeps its own), and write
their figures without pyplot."""

import os
import subprocess
import sys
from pathlib import Path

import pathlearn

SCRIPT = """
import sys
import matplotlib
before = matplotlib.get_backend()
import pathlearn.cli, pathlearn.reports, pathlearn.reports.demo, pathlearn.reports.figures, pathlearn.reports.report
from pathlearn.reports import plots
ax = plots.plot_learning_curve([0, 1, 2], {"pose error": [10.0, 1.0, 0.1]}, ax=plots.axes())
plots.save(ax, sys.argv[1])
print(before, matplotlib.get_backend(), "matplotlib.pyplot" in sys.modules)
"""


def test_importing_and_writing_figures_keeps_the_backend(tmp_path):
    # svg: a backend that is not Agg and needs no display, as a notebook's would be not Agg
    env = {**os.environ, "MPLBACKEND": "svg", "PYTHONPATH": str(Path(pathlearn.__file__).parents[1])}
    png = tmp_path / "curve.png"
    done = subprocess.run([sys.executable, "-c", SCRIPT, str(png)], env=env, capture_output=True, text=True, check=True)
    assert done.stdout.split() == ["svg", "svg", "False"]
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_plot_functions_draw_on_new_pyplot_figures_of_the_callers_backend():
    from pathlearn.reports import plots

    ax = plots.plot_learning_curve([0, 1], {"pose error": [1.0, 0.1]})
    assert ax.figure.canvas.manager is not None  # a pyplot figure: shown by the caller's backend
    import matplotlib.pyplot as plt

    plt.close(ax.figure)
