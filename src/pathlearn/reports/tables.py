"""Plain-text tables in the paper's layout, each of our values beside the paper's."""

from __future__ import annotations

from .paper import TABLE1, TABLE2, TABLE3

#: Table 1 rows: JSON key -> (label, unit)
CRITERIA = {
    **{f"joint{j}_mrad": (f"pose error of joint {j}", "mrad") for j in range(1, 7)},
    "pose_mm": ("cartesian pose error", "mm"),
    "path_mm": ("cartesian path error", "mm"),
    "trailing_mm": ("cartesian trailing error", "mm"),
}
#: Table 1 columns: JSON key -> heading
COLUMNS = {"without": "without learning", "commands": "mod. of commands", "feedforward": "feedforward control"}


def _cell(ours, paper) -> str:
    ours_s = "-" if ours is None else f"{ours:.3f}"
    paper_s = "-" if paper is None else f"{paper:.3f}"
    return f"{ours_s:>8} ({paper_s:>7})"


def _once(values: list) -> list:
    """``values`` with each one repeating its predecessor blanked (``""``): a table's group shown once."""
    return ["" if k and v == values[k - 1] else v for k, v in enumerate(values)]


def format_table1(ours: dict, paper: dict = TABLE1) -> str:
    """Table 1: the nine criteria for each column of ``ours`` (``without``, ``commands``,
    ``feedforward`` -> criterion -> value), as ``ours (paper)``."""
    columns = [c for c in COLUMNS if c in ours]
    label_w = max(len(label) + len(unit) + 3 for label, unit in CRITERIA.values())
    head = " " * label_w + "".join(f"{COLUMNS[c]:>20}" for c in columns)
    lines = ["Table 1. Horizontal circle at 375 mm/s: ours (paper)", head]
    for key, (label, unit) in CRITERIA.items():
        cells = "".join(f"{_cell(ours[c].get(key), paper.get(c, {}).get(key)):>20}" for c in columns)
        lines.append(f"{label + ' [' + unit + ']':<{label_w}}{cells}")
    return "\n".join(lines)


def format_table2(rows: list[dict], paper: list[dict] = TABLE2) -> str:
    """Table 2: per path and speed the Cartesian pose error [mm] without and with feedforward,
    as ``ours (paper)``; rows are matched to the paper's by ``path`` and ``speed_mm_s``."""
    ref = {(r["path"], r["speed_mm_s"]): r for r in paper}
    path_w = max([len(r["path"]) for r in rows] + [4])
    lines = [
        "Table 2. Cartesian pose error [mm]: ours (paper)",
        f"{'path':<{path_w}} {'speed':>9} {'without feedforward':>20} {'with feedforward':>20}",
    ]
    for r, name in zip(rows, _once([r["path"] for r in rows])):
        p = ref.get((r["path"], r["speed_mm_s"]), {})
        lines.append(
            f"{name:<{path_w}} {r['speed_mm_s']:>4} mm/s"
            f"{_cell(r['without_mm'], p.get('without_mm')):>20} {_cell(r['feedforward_mm'], p.get('feedforward_mm')):>20}"
        )
    return "\n".join(lines)


def format_table3(rows: list[dict], paper: list[dict] = TABLE3) -> str:
    """Table 3: mean radial path error [mm] along the contour per test, as ``ours (paper)``, with
    the simulator's true error beside (the paper had none); rows matched by ``test``."""
    ref = {r["test"]: r for r in paper}
    head = f"{'test':>4} {'speed':>9} {'controller':>12} {'measured':>18} {'contour diff.':>18} {'sensed total':>18} {'true':>9}"
    lines = ["Table 3. Mean radial path error [mm] in contact: ours (paper)", head]
    for r in rows:
        p = ref.get(r["test"], {})
        cells = "".join(f"{_cell(r[k], p.get(k)):>19}" for k in ("measured_mm", "contour_difference_mm", "sensed_total_mm"))
        true = "-" if r.get("true_mm") is None else f"{r['true_mm']:.3f}"
        lines.append(f"{r['test']:>4} {r['speed_mm_s']:>4} mm/s {r['controller']:>12}{cells} {true:>9}")
    return "\n".join(lines)


def format_beyond_paper(rows: list[dict]) -> str:
    """Beyond the paper, on the paper's paths: per row (``table``, ``path``, ``speed_mm_s``) the
    Cartesian pose error [mm] with eq. (4) and with ours, each as ``value (paper)``, the paper's
    figure ``paper_mm`` being that of its feedforward, eq. (4)."""
    path_w = max([len(r["path"]) for r in rows] + [4])
    lines = [
        "Beyond the paper (a). The paper's paths, Cartesian pose error [mm]: eq. (4) and ours (paper)",
        f"{'':<8} {'path':<{path_w}} {'speed':>9} {'eq. (4)':>20} {'ours':>20}",
    ]
    tables, paths = _once([r["table"] for r in rows]), _once([(r["table"], r["path"]) for r in rows])
    for r, table, path in zip(rows, tables, paths):
        path = path and r["path"]
        lines.append(f"{table:<8} {path:<{path_w}} {r['speed_mm_s']:>4} mm/s{_cell(r['eq4_mm'], r['paper_mm']):>20} {_cell(r['ours_mm'], r['paper_mm']):>20}")
    return "\n".join(lines)


def format_beyond_suite(rows: list[dict]) -> str:
    """Beyond the paper, on the test paths of the suite: per row (``path``, ``speed_mm_s``,
    ``payload_kg``) the Cartesian pose error [mm] without, with eq. (4) and with ours, and the
    factor over without (the paper has no figures for these paths)."""
    path_w = max([len(r["path"]) for r in rows] + [4])
    lines = [
        "Beyond the paper (b). Test paths of the suite, Cartesian pose error [mm] (factor over without)",
        f"{'path':<{path_w}} {'speed':>9} {'kg':>4} {'without':>9} {'eq. (4)':>18} {'ours':>18}",
    ]
    for r in rows:
        cells = "".join(f"{r[k]:>10.4f} ({r['without_mm'] / r[k]:5.0f}x)" for k in ("eq4_mm", "ours_mm"))
        lines.append(f"{r['path']:<{path_w}} {r['speed_mm_s']:>4} mm/s {r['payload_kg']:>4g} {r['without_mm']:>9.3f}{cells}")
    return "\n".join(lines)


def format_true_accuracy(table: dict) -> str:
    """True accuracy (:meth:`TrueAccuracy.table <pathlearn.reports.results.TrueAccuracy.table>`):
    TRUE mean Cartesian pose errors [mm] of Table 1's learned commands from the encoders and from
    the tracker, and of Table 2's paths with the paper's feedforward (eq. 4, encoder-trained) and
    with ours trained on the tracker-learned training path, the tracker removed; the encoders'
    figure of each tracker-learned run in parentheses."""
    t1 = table["table1"]
    enc, trk = t1["encoder_learned"], t1["tracker_learned"]
    rows = table["table2"]
    path_w = max([len(r["path"]) for r in rows] + [len(t1["path"]), 4])
    lines = [
        "True accuracy. TRUE Cartesian pose error [mm] (link side), learned from the encoders and from a laser tracker (its encoders)",
        f"{'':<8} {'path':<{path_w}} {'speed':>9} {'encoder-learned':>16} {'tracker-learned':>20}",
        f"{'Table 1':<8} {t1['path']:<{path_w}} {t1['speed_mm_s']:>4} mm/s {enc['true_mm']:>16.3f} {trk['true_mm']:>10.3f} ({trk['encoders_mm']:>7.3f})",
    ]
    for i, (r, name) in enumerate(zip(rows, _once([r["path"] for r in rows]))):
        lines.append(
            f"{'Table 2' if i == 0 else '':<8} {name:<{path_w}} {r['speed_mm_s']:>4} mm/s {r['encoder_trained_true_mm']:>16.3f} "
            f"{r['tracker_trained_true_mm']:>10.3f} ({r['tracker_trained_encoders_mm']:>7.3f})"
        )
    return "\n".join(lines)
