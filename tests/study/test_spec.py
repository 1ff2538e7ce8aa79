"""Study files: the layout read into jobs, keys, and bad inputs named by their key."""

from __future__ import annotations

import copy
from pathlib import Path

import pytest

import pathlearn as pl
from pathlearn.errors import FormatError

from .conftest import N_JOBS, TINY

EXAMPLE = Path(__file__).parents[2] / "examples" / "study.toml"


def test_the_example_study_parses_into_its_grid():
    study = pl.study.read_spec(EXAMPLE)
    assert study.source == EXAMPLE and study.name == "payloads-and-speeds"
    assert study.methods == ("eq4", "ours", "learn")
    n_robots = len(study.robots)
    assert n_robots == 3 * 2  # payloads x seeds
    assert len(study.jobs) == n_robots * len(study.paths) * 3
    assert len({pl.study.job_key(job) for job in study.jobs}) == len(study.jobs)
    assert {p["shape"] for p in study.paths} == {"circle", "rectangle", "line"}


def test_a_dict_gives_the_jobs_of_the_file_it_would_be(tmp_path):
    study = pl.study.read_spec(TINY)
    assert len(study.jobs) == N_JOBS and study.source is None
    job = study.jobs[0]
    assert set(job) == {"robot", "learning", "path", "method", "measure", "training"}
    assert job["robot"] == {"payload_kg": 5.0, "dt_s": 0.008, "seed": 0}
    assert job["path"]["centre_m"] == [0.8, 0.0, 0.8] and job["path"]["orientation"] == "downside"
    learn = [j for j in study.jobs if j["method"] == "learn"]
    assert learn and all("training" not in j for j in learn)  # learning a path does not depend on the training path
    # grid order: robots, then paths with their axes, then methods
    assert [(j["robot"]["payload_kg"], j["path"]["speed_m_s"], j["method"]) for j in study.jobs[:4]] == [
        (5.0, 0.2, "eq4"),
        (5.0, 0.2, "ours"),
        (5.0, 0.2, "learn"),
        (5.0, 0.4, "eq4"),
    ]


def test_the_input_dict_is_left_alone():
    spec = copy.deepcopy(TINY)
    pl.study.read_spec(spec)
    assert spec == TINY


def test_a_key_is_the_job_not_its_place_or_spelling():
    a = pl.study.read_spec(TINY)
    reordered = copy.deepcopy(TINY)
    reordered["robot"] = {"payload": [25, 5]}  # other order, integers
    b = pl.study.read_spec(reordered)
    assert {pl.study.job_key(j) for j in a.jobs} == {pl.study.job_key(j) for j in b.jobs}
    more = copy.deepcopy(TINY)
    more["learning"]["iterations"] = 3
    c = pl.study.read_spec(more)
    assert not {pl.study.job_key(j) for j in a.jobs} & {pl.study.job_key(j) for j in c.jobs}


def _with(change):
    spec = copy.deepcopy(TINY)
    change(spec)
    return spec


BAD = [
    ("unknown section", lambda s: s.update(robots={}), r"^spec: \[robots\]: unknown section"),
    ("unknown key", lambda s: s["robot"].update(mass=3), r"^spec: \[robot\]\.mass: unknown key; \[robot\] has payload, dt, seed"),
    ("payload below 0", lambda s: s["robot"].update(payload=[5.0, -1.0]), r"^spec: \[robot\]\.payload: expected a number >= 0 kg, got -1.0 \(item 2\)"),
    ("payload a string", lambda s: s["robot"].update(payload="heavy"), r"^spec: \[robot\]\.payload: expected a number >= 0 kg, got 'heavy'"),
    ("payload twice", lambda s: s["robot"].update(payload=[5.0, 5]), r"^spec: \[robot\]\.payload: 5.0 is listed twice"),
    ("empty axis", lambda s: s["robot"].update(seed=[]), r"^spec: \[robot\]\.seed: expected a value or a non-empty list"),
    (
        "dt not whole ms",
        lambda s: s["robot"].update(dt=0.0085),
        r"^spec: \[robot\]\.dt: expected a positive whole multiple of the servo period 0.001 s, got 0.0085 s",
    ),
    ("seed negative", lambda s: s["robot"].update(seed=-1), r"^spec: \[robot\]\.seed: expected a seed, an integer >= 0, got -1"),
    (
        "period",
        lambda s: s["robot"].update(dt=[0.008, 0.012]),
        r"^spec: \[learning\]\.period: expected a multiple of every \[robot\]\.dt, got 0.016 s with dt = 0.012 s",
    ),
    ("iterations", lambda s: s["learning"].update(iterations=0), r"^spec: \[learning\]\.iterations: expected a number of iterations, an integer >= 1, got 0"),
    ("method", lambda s: s["study"].update(methods=["eq4", "eq5"]), r"^spec: \[study\]\.methods: expected a method one of 'eq4', 'ours', 'learn', got 'eq5'"),
    ("no paths", lambda s: s.pop("paths"), r"^spec: \[\[paths\]\]: missing; a study needs at least one"),
    ("shape", lambda s: s["paths"][1].update(shape="spiral"), r"^spec: \[\[paths\]\]\[2\]\.shape: expected one of 'circle', 'rectangle', 'line', got 'spiral'"),
    ("no size", lambda s: s["paths"][0].pop("size"), r"^spec: \[\[paths\]\]\[1\]\.size: missing"),
    ("speed 0", lambda s: s["paths"][0].update(speed=[0.2, 0.0]), r"^spec: \[\[paths\]\]\[1\]\.speed: expected a number > 0 m/s, got 0.0 \(item 2\)"),
    ("region", lambda s: s["paths"][0].update(region="kitchen"), r"^spec: \[\[paths\]\]\[1\]\.region: expected a region name one of 'centre'"),
    ("plane", lambda s: s["paths"][0].update(plane="diagonal"), r"^spec: \[\[paths\]\]\[1\]\.plane: expected one of 'horizontal', 'vertical', 'xz'"),
    (
        "path twice",
        lambda s: s["paths"].append(dict(s["paths"][0])),
        r"^spec: \[\[paths\]\]: the path circle r 50 mm horizontal, centre at 0.2 m/s is listed twice",
    ),
    ("training list", lambda s: s["training"].update(speed=[0.3, 0.4]), r"^spec: \[training\]\.speed: expected one value, not a list"),
    ("paper with size", lambda s: s.update(training={"shape": "paper", "size": 0.1}), r"^spec: \[training\]\.size: not with shape = 'paper'"),
    ("measure", lambda s: s.update(measure={"errors": ["laser"]}), r"^spec: \[measure\]\.errors: expected one of 'encoder', 'true', got 'laser'"),
]


@pytest.mark.parametrize(("change", "match"), [pytest.param(c, m, id=i) for i, c, m in BAD])
def test_bad_studies_are_refused_naming_the_key(change, match):
    with pytest.raises(FormatError, match=match):
        pl.study.read_spec(_with(change))


def test_a_bad_file_is_named(tmp_path):
    bad = tmp_path / "study.toml"
    bad.write_text('[robot]\npayload = [5, "x"]\n[[paths]]\nshape = "circle"\nsize = 0.1\nspeed = 0.2\n')
    with pytest.raises(FormatError, match=r"study\.toml: \[robot\]\.payload: expected a number >= 0 kg, got 'x' \(item 2\)"):
        pl.study.read_spec(bad)
    bad.write_text("[robot\n")
    with pytest.raises(FormatError, match=r"study\.toml: not a valid TOML file"):
        pl.study.read_spec(bad)
    with pytest.raises(FileNotFoundError, match="spec: no such file"):
        pl.study.read_spec(tmp_path / "missing.toml")
    with pytest.raises(TypeError, match="spec: expected a study file"):
        pl.study.read_spec(3)
