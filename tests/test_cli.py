import pytest

from pathlearn.cli import main


def test_circle_prints_errors_without_learning(capsys):
    assert main(["circle", "--speed", "0.25", "--radius", "0.1"]) == 0
    out = capsys.readouterr().out
    assert "horizontal circle r=100 mm at 250 mm/s" in out
    pose = [float(line.split()[1]) for line in out.splitlines() if line.strip().startswith("pose_mm")]
    assert len(pose) == 2 and all(5.0 < p < 50.0 for p in pose)  # lagging by tens of ms: millimetres


def test_bad_input_is_an_error_message_not_a_traceback(capsys):
    assert main(["circle", "--radius", "-0.1"]) == 2
    assert "pathlearn: error: radius: expected a finite number > 0" in capsys.readouterr().err


def test_unknown_command_exits_with_usage():
    with pytest.raises(SystemExit):
        main(["fly"])
