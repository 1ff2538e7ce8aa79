"""The quick demo, run once for the whole session through the command line, shared by every
test of the demo, its JSON, its report and Table 3."""

import contextlib
import io
import json
from dataclasses import dataclass
from pathlib import Path

import pytest

import pathlearn.reports.demo as demo_module
from pathlearn.cli import main
from pathlearn.reports.results import DemoResult

#: Seed of the shared demo; Table 3's tests were written for its numbers.
SEED = 1


@dataclass(frozen=True)
class QuickDemo:
    seed: int  # given to the command line
    out: Path  # the output folder
    json: dict  # the JSON it wrote (to --json)
    result: DemoResult  # what run_demo returned to the command line
    printed: str  # what the command line printed (stdout)


@pytest.fixture(scope="session")
def quick_demo(tmp_path_factory) -> QuickDemo:
    out = tmp_path_factory.mktemp("demo")
    returned, original = [], demo_module.run_demo

    def run_demo(**kwargs):
        returned.append(original(**kwargs))
        return returned[-1]

    argv = ["demo", "--quick", "--no-progress", "--out", str(out), "--json", str(out / "numbers.json"), "--seed", str(SEED)]
    printed = io.StringIO()
    with pytest.MonkeyPatch.context() as mp, contextlib.redirect_stdout(printed):
        mp.setattr(demo_module, "run_demo", run_demo)  # keep the typed result the command line gets
        assert main(argv) == 0
    return QuickDemo(SEED, out, json.loads((out / "numbers.json").read_text()), returned[0], printed.getvalue())


@pytest.fixture(scope="session")
def table3(quick_demo):
    return quick_demo.result.table3
