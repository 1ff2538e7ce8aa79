"""A study's Markdown summary and its figures: errors against speed per payload, per method."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..reports import plots
from .spec import Study

__all__ = ["FIGURE", "SUMMARY", "cell_means", "write_summary"]

#: File name of the summary in the results folder.
SUMMARY = "summary.md"
#: File name of the figure of each error source ("encoder", "true").
FIGURE = "error-vs-speed-{source}.png"
#: Words for the error sources.
SOURCES = {"encoder": "the motor encoders' view (what learning sees)", "true": "the true link-side errors (what a laser tracker would see)"}
#: Failed jobs listed in the summary at most (all are in results.parquet).
MAX_FAILED = 50


def _metric(table) -> str:
    """The metric the summary shows: pose if measured, else the first one measured."""
    measured = [c.split("_")[2] for c in table.columns if c.startswith("without_")]
    return "pose" if "pose" in measured else measured[0]


def cell_means(table, source: str, metric: str = "pose"):
    """Per (method, payload, speed) cell the number of jobs that succeeded and the means of their
    error with the method and without learning (mm), over every other axis (paths, seeds, periods);
    a DataFrame with columns ``method, payload_kg, speed_m_s, jobs, with_mm, without_mm, gain``,
    the methods in the table's order."""
    ok = table[table["error"].isna()]
    column, without = f"{source}_{metric}_mm", f"without_{source}_{metric}_mm"
    cells = ok.groupby(["method", "payload_kg", "speed_m_s"], sort=True).agg(jobs=(column, "size"), with_mm=(column, "mean"), without_mm=(without, "mean"))
    cells = cells.reset_index()
    cells["gain"] = cells["without_mm"] / cells["with_mm"]
    order = {m: i for i, m in enumerate(dict.fromkeys(table["method"]))}  # the study's order of methods
    return cells.sort_values(["method", "payload_kg", "speed_m_s"], key=lambda c: c.map(order) if c.name == "method" else c, ignore_index=True)


def _figure(table, source: str, metric: str, path: Path) -> Path:
    """One axes per payload: the error with each method and without, against speed."""
    cells = cell_means(table, source, metric)
    payloads = sorted(set(table["payload_kg"]))
    fig, axes = plots.grid(len(payloads), cols=min(3, len(payloads)))
    for ax, payload in zip(axes, payloads):
        here = cells[cells["payload_kg"] == payload]
        curves = {}
        if len(here):
            without = here.groupby("speed_m_s")["without_mm"].mean()
            curves["without learning"] = (without.index.to_numpy() * 1e3, without.to_numpy())
        for method in dict.fromkeys(table["method"]):
            m = here[here["method"] == method]
            curves[method] = (m["speed_m_s"].to_numpy() * 1e3, m["with_mm"].to_numpy())
        plots.plot_error_vs_speed(curves, ax=ax, title=f"payload {payload:g} kg", ylabel=f"mean {metric} error, {source} [mm]")
    fig.suptitle(f"Error against speed: {SOURCES[source]}", fontsize="medium")
    fig.savefig(path, dpi=120)
    return path


def _markdown_table(header: list[str], rows: list[list[str]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---:" if i else "---" for i in range(len(header))) + "|"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return lines


def _number(value: float, digits: int = 4) -> str:
    return "-" if value is None or not np.isfinite(value) else f"{value:.{digits}g}"


def write_summary(table, out, *, study: Study | None = None, ran: int | None = None, found: int = 0, elapsed_s: float | None = None, where: str = "") -> Path:
    """Write ``summary.md`` and its figures (:data:`FIGURE`) for a study's ``table`` into the folder ``out``.

    Parameters
    ----------
    table : pandas.DataFrame, :func:`~pathlearn.study.run`'s result (or ``results.parquet``)
    out : str or path, an existing folder
    study : Study, optional, its axes listed in the summary
    ran, found : int, jobs run now and found from an earlier run
    elapsed_s : float s, optional, how long the jobs run now took
    where : str, where they ran ("2 Dask workers")

    Returns
    -------
    Path of the summary
    """
    out = Path(out)
    metric = _metric(table)
    sources = [s for s in SOURCES if f"without_{s}_{metric}_mm" in table.columns]
    failed = table[table["error"].notna()]
    name = study.name if study is not None else "study"
    lines = [f"# Study: {name}", ""]
    counts = f"{len(table)} jobs"
    if ran is not None:
        counts += f": {ran} run now"
        if elapsed_s is not None:
            counts += f" in {elapsed_s:.1f} s" + (f" on {where}" if where else "")
        counts += f", {found} found from an earlier run"
    lines += [f"{counts}; {len(failed)} failed. Every row is in `results.parquet` (one row per job).", ""]
    robot = ["payload_kg", "dt_s", "seed"]
    identify_s = table.drop_duplicates(robot)["identify_wall_s"].sum()
    train_s = table[table["method"] != "learn"].drop_duplicates(robot)["train_wall_s"].sum()
    lines += [
        f"Wall time, summed over the workers: {table['wall_s'].sum():.1f} s in the jobs, {identify_s:.1f} s identifying and "
        f"{train_s:.1f} s training (once per robot).",
        "",
    ]
    if study is not None:
        lines += _markdown_table(["axis", "values"], [[k, v] for k, v in study.describe().items()]) + [""]
    figures = []
    for source in sources:
        cells = cell_means(table, source, metric)
        lines += [f"## Mean {metric} error, {SOURCES[source]}", ""]
        lines += [
            f"Mean of `{source}_{metric}_mm` over the jobs of each cell that succeeded (every path, seed and command period), "
            f"without learning the same paths' `without_{source}_{metric}_mm`; gain = without / with.",
            "",
        ]
        rows = [
            [r.method, f"{r.payload_kg:g}", f"{r.speed_m_s * 1e3:g}", str(r.jobs), _number(r.with_mm), _number(r.without_mm), _number(r.gain, 3)]
            for r in cells.itertuples()
        ]
        lines += _markdown_table(["method", "payload [kg]", "speed [mm/s]", "jobs", "with [mm]", "without [mm]", "gain"], rows) + [""]
        if len(cells):
            figure = _figure(table, source, metric, out / FIGURE.format(source=source))
            figures.append(figure)
            lines += [f"![error against speed, {source}]({figure.name})", ""]
    if len(failed):
        lines += ["## Failed jobs", ""]
        shown = failed.head(MAX_FAILED)
        rows = [
            [r.method, f"{r.payload_kg:g}", str(r.seed), f"{r.dt_s * 1e3:g}", r.path, f"{r.speed_m_s * 1e3:g}", str(r.error).replace("|", "/")]
            for r in shown.itertuples()
        ]
        lines += _markdown_table(["method", "payload [kg]", "seed", "dt [ms]", "path", "speed [mm/s]", "error"], rows)
        if len(failed) > MAX_FAILED:
            lines += ["", f"... and {len(failed) - MAX_FAILED} more (the `error` column of results.parquet)."]
        lines += ["", "A failed job is run again when the study runs again into this folder."]
    path = out / "summary.md"
    path.write_text("\n".join(lines).rstrip() + "\n")
    return path
