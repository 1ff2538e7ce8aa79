"""Which files the demo may overwrite: those an earlier demo listed in the folder's manifest."""

from pathlib import Path

from pathlearn.reports import output
from pathlearn.reports.figures import FIGURES


def test_demo_files_are_the_report_the_figures_and_the_json(tmp_path):
    files = output.demo_files(tmp_path, tmp_path / "x.json")
    assert [p.name for p in files] == ["report.md", *FIGURES.values(), "x.json"]


def test_only_files_no_demo_wrote_are_foreign(tmp_path):
    out, elsewhere = tmp_path / "out", tmp_path / "numbers.json"
    out.mkdir()
    assert output.foreign_files(out, elsewhere) == []  # nothing there yet
    (out / "report.md").write_text("mine")
    elsewhere.write_text("mine")
    assert output.foreign_files(out, elsewhere) == [out / "report.md", elsewhere]
    output.record(out, elsewhere)
    assert output.foreign_files(out, elsewhere) == []
    output.record(out, out / output.DEFAULT_JSON)  # a later demo with the default JSON keeps the earlier entries
    assert output.foreign_files(out, elsewhere) == []


def test_the_manifest_names_files_inside_the_folder_relative_to_it(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    output.record(out, out / output.DEFAULT_JSON)
    moved = tmp_path / "moved"
    out.rename(moved)
    (moved / "report.md").write_text("from the earlier demo")
    assert output.foreign_files(moved, moved / output.DEFAULT_JSON) == []


def test_an_unreadable_manifest_lists_nothing(tmp_path):
    (tmp_path / output.MANIFEST).write_text("not json")
    (tmp_path / "report.md").write_text("mine")
    assert output.foreign_files(tmp_path, tmp_path / "results.json") == [Path(tmp_path / "report.md")]
