from pathlearn.reports import PAPER, format_table1, format_table2


def test_table1_puts_ours_beside_the_paper():
    ours = {c: {k: 1.0 + i for i, k in enumerate(PAPER["table1"]["without"])} for c in ("without", "commands")}
    text = format_table1(ours)
    lines = text.splitlines()
    assert lines[1].split() == ["without", "learning", "mod.", "of", "commands"]
    assert lines[2] == "pose error of joint 1 [mrad]      1.000 ( 38.736)     1.000 (  0.109)"
    assert lines[-1].startswith("cartesian trailing error [mm]") and lines[-1].endswith("9.000 ( 22.994)     9.000 (  0.051)")


def test_table2_matches_rows_by_path_and_speed_and_marks_missing_values():
    rows = [
        {"path": "hor. circle, gripper downside", "speed_mm_s": 375, "without_mm": 20.0, "feedforward_mm": 0.1},
        {"path": "hor. circle, gripper downside", "speed_mm_s": 188, "without_mm": 10.0, "feedforward_mm": None},
        {"path": "a path of ours", "speed_mm_s": 100, "without_mm": 5.0, "feedforward_mm": 0.05},
    ]
    lines = format_table2(rows).splitlines()
    assert lines[2].split() == ["hor.", "circle,", "gripper", "downside", "375", "mm/s", "20.000", "(", "23.091)", "0.100", "(", "0.216)"]
    assert lines[3].split() == ["188", "mm/s", "10.000", "(", "13.546)", "-", "(", "0.134)"]
    assert lines[4].split()[-6:] == ["5.000", "(", "-)", "0.050", "(", "-)"]


def test_table3_layout_and_missing_values():
    from pathlearn.reports import format_table3

    rows = [dict(r, measured_mm=0.5, true_mm=0.25) for r in PAPER["table3"][:2]]
    lines = format_table3(rows).splitlines()
    assert lines[2].split() == ["1", "31", "mm/s", "feedforward", "0.500", "(", "0.036)", "-", "(", "-)", "-", "(", "-)", "0.250"]
    assert lines[3].split()[4:] == ["0.500", "(", "0.037)", "0.048", "(", "0.048)", "0.046", "(", "0.046)", "0.250"]
