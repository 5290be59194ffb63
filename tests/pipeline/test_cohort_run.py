"""Cohort manifest validation and the resumable parallel runner (with fake trial functions)."""

from __future__ import annotations

import os
import time
from concurrent.futures import Future
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path
from typing import Any

import pytest

from gaitfsr.errors import InputError
from gaitfsr.pipeline.cohort import ManifestRow, TrialStatus, read_manifest, record_path, run_trials

HEADER = "participant,group,condition,trial,height_m,mass_kg\n"


def _calls(out: Path) -> list[str]:
    log = out / "calls.log"
    return log.read_text().split() if log.exists() else []


def fake_assess(row: ManifestRow, trial_dir: Path) -> dict[str, Any]:
    """Module-level (picklable) stand-in for assess: fails, crashes or answers by name."""
    with (trial_dir.parents[1] / "calls.log").open("a") as log:
        log.write(row.key + "\n")
    if row.participant == "bad":
        raise InputError(f"{row.trial.name}: marker 'LHEE' not found")
    if row.participant == "bug":
        raise ZeroDivisionError("division by zero")
    if row.participant == "crash":
        os._exit(11)  # a worker dying the way a segfaulting reader would
    time.sleep(0.2)
    (trial_dir / "summary.json").write_text("{}")
    return {
        "pid": os.getpid(),
        "size": row.trial.stat().st_size,
        "height_m": row.height_m,
        "label": f"{row.participant}/{row.condition}",
    }


def _write_trials(folder: Path, names: list[str]) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    for i, name in enumerate(names):
        (folder / name).write_bytes(b"x" * (10 + i))


def _manifest(tmp_path: Path, lines: list[str], header: str = HEADER) -> Path:
    path = tmp_path / "study" / "manifest.csv"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(header + "".join(line + "\n" for line in lines))
    return path


@pytest.fixture
def study(tmp_path: Path) -> Path:
    _write_trials(tmp_path / "study" / "data", [f"t{i}.c3d" for i in range(5)])
    return _manifest(
        tmp_path,
        [
            "p1,non-disabled,low,data/t0.c3d,1.75,70",
            "p1,non-disabled,high,data/t1.c3d,1.75,70",
            "bad,disabled,low,data/t2.c3d,,",
            "p2,disabled,high,data/t3.c3d,1.80,",
            "",
            "p3,non-disabled,low,data/t4.c3d,,",
        ],
    )


def test_manifest_resolves_relative_paths_and_optional_columns(study: Path) -> None:
    rows = read_manifest(study)
    assert [r.participant for r in rows] == ["p1", "p1", "bad", "p2", "p3"]
    assert rows[0].trial == (study.parent / "data" / "t0.c3d").resolve()
    assert rows[0].height_m == 1.75 and rows[0].mass_kg == 70.0
    assert rows[2].height_m is None and rows[2].mass_kg is None
    assert rows[3].height_m == 1.80 and rows[3].mass_kg is None
    assert rows[4].line == 7  # the blank line is skipped but counted
    assert len({r.key for r in rows}) == 5


def test_manifest_without_optional_columns(tmp_path: Path) -> None:
    _write_trials(tmp_path / "study", ["a.c3d"])
    path = _manifest(
        tmp_path, ["p,disabled,low,a.c3d"], header="participant,group,condition,trial\n"
    )
    (row,) = read_manifest(path)
    assert row.height_m is None and row.trial.name == "a.c3d"


@pytest.mark.parametrize(
    ("header", "line", "message"),
    [
        (
            "participant,group,condtion,trial\n",
            "p,disabled,low,t0.c3d",
            "unknown column.*'condtion'",
        ),
        ("participant,group,trial\n", "p,g,t0.c3d", "missing required column.*condition"),
        (HEADER, "p,disabled,low,nope.c3d,,", "line 2: trial file 'nope.c3d' not found"),
        (
            HEADER,
            "p,disabled,low,t0.c3d,175,",
            r"line 2: height_m must be a number in \[0.5, 2.5\]",
        ),
        (HEADER, "p,disabled,low,t0.c3d,1.7,heavy", "line 2: mass_kg must be a number"),
        (HEADER, "p,,c,t0.c3d,,", "line 2: column 'group' is empty"),
        (HEADER, "p,disabled,low,t0.c3d,,,extra", "more cells than the header"),
        (HEADER, "", "lists no trials"),
        (
            HEADER.replace("\n", ",perturbation\n"),
            "p,children,level,t0.c3d,,,wobble 1Hz",
            "line 2: perturbation 'wobble 1Hz': write 'none'",
        ),
        (
            HEADER.replace("\n", ",perturbation\n"),
            "p,children,level,t0.c3d,,,vertical 1Hz 5",
            "line 2: perturbation 'vertical 1Hz 5': cannot read '5'",
        ),
        (
            HEADER.replace("\n", ",perturbation\n"),
            "p,children,level,t0.c3d,,,rotation 1Hz 1e9deg",
            r"line 2: perturbation .* must be at most 30 deg",
        ),
    ],
)
def test_manifest_errors_name_the_problem(
    tmp_path: Path, header: str, line: str, message: str
) -> None:
    _write_trials(tmp_path / "study", ["t0.c3d"])
    path = _manifest(tmp_path, [line] if line else [], header=header)
    with pytest.raises(InputError, match=message):
        read_manifest(path)


def test_manifest_duplicates_and_missing_file(tmp_path: Path) -> None:
    _write_trials(tmp_path / "study", ["t0.c3d"])
    path = _manifest(tmp_path, ["p,disabled,low,t0.c3d,,", "q,disabled,low,./t0.c3d,,"])
    with pytest.raises(InputError, match="already listed on line 2"):
        read_manifest(path)
    _write_trials(tmp_path / "study", ["t0.c3d", "t1.c3d"])
    path = _manifest(tmp_path, ["p,disabled,low,t0.c3d,,", "p,disabled,Lp,t1.c3d,,"])
    with pytest.raises(InputError, match="line 3: participant 'p' already has a 'low' trial"):
        read_manifest(path)
    with pytest.raises(InputError, match=r"manifest .*missing\.csv not found"):
        read_manifest(tmp_path / "missing.csv")
    empty = tmp_path / "empty.csv"
    empty.write_text("")
    with pytest.raises(InputError, match="is empty"):
        read_manifest(empty)


def test_failures_are_recorded_and_the_rest_go_on(study: Path, tmp_path: Path) -> None:
    out = tmp_path / "out"
    seen: list[str] = []
    run = run_trials(
        read_manifest(study), out, fake_assess, workers=2, on_done=lambda r: seen.append(r.row.key)
    )
    assert [r.status for r in run.records] == [
        TrialStatus.OK,
        TrialStatus.OK,
        TrialStatus.FAILED,
        TrialStatus.OK,
        TrialStatus.OK,
    ]
    bad = run.records[2]
    assert "marker 'LHEE' not found" in bad.error and bad.exit_code == 2
    assert sorted(seen) == sorted(r.row.key for r in run.records)
    for record in run.records:
        assert record_path(out, record.row).is_file()
    assert run.records[3].values["height_m"] == 1.80
    assert len({r.values["pid"] for r in run.succeeded}) == 2  # both workers were used


def test_rerun_resumes_and_recomputes_what_changed(study: Path, tmp_path: Path) -> None:
    out = tmp_path / "out"
    rows = read_manifest(study)
    run_trials(rows, out, fake_assess, workers=1)
    assert len(_calls(out)) == 5
    second = run_trials(rows, out, fake_assess, workers=1)
    # only the failed trial is tried again; the four good ones are reused from disk
    assert _calls(out)[5:] == [rows[2].key]
    assert [r.reused for r in second.records] == [True, True, False, True, True]
    assert (
        second.records[0].values == run_trials(rows, out, fake_assess, workers=1).records[0].values
    )
    # a changed trial file invalidates its record
    rows[0].trial.write_bytes(b"changed content")
    third = run_trials(rows, out, fake_assess, workers=1)
    assert not third.records[0].reused and third.records[0].values["size"] == 15
    assert third.records[1].reused


def test_a_changed_manifest_row_is_recomputed(study: Path, tmp_path: Path) -> None:
    out = tmp_path / "out"
    rows = read_manifest(study)
    run_trials(rows[:1], out, fake_assess, workers=1)
    changed = ManifestRow(
        **{**{f: getattr(rows[0], f) for f in ManifestRow.__dataclass_fields__}, "height_m": 1.6}
    )
    again = run_trials([changed], out, fake_assess, workers=1)
    assert not again.records[0].reused and again.records[0].values["height_m"] == 1.6


def test_a_crashing_worker_fails_only_its_trial(tmp_path: Path) -> None:
    _write_trials(tmp_path / "study", ["a.c3d", "b.c3d", "c.c3d", "d.c3d"])
    path = _manifest(
        tmp_path,
        [
            "p1,disabled,low,a.c3d,,",
            "crash,disabled,low,b.c3d,,",
            "bug,disabled,low,c.c3d,,",
            "p4,disabled,low,d.c3d,,",
        ],
    )
    run = run_trials(read_manifest(path), tmp_path / "out", fake_assess, workers=2)
    status = {r.row.participant: r for r in run.records}
    assert status["p1"].ok and status["p4"].ok
    assert not status["crash"].ok and "worker process died" in status["crash"].error
    assert not status["bug"].ok and "ZeroDivisionError" in status["bug"].error
    assert status["bug"].exit_code == 3


class _PoolThatBreaksOnSecondSubmit:
    """Runs tasks inline; its second ``submit`` finds the pool broken, as a real pool is
    when a worker dies between ``wait()`` returning and the next submission (the race CI hit)."""

    submits = 0

    def __init__(self, max_workers: int, mp_context: Any = None, initializer: Any = None) -> None:
        self.max_workers = max_workers

    def __enter__(self) -> _PoolThatBreaksOnSecondSubmit:
        return self

    def __exit__(self, *exc: object) -> None:
        return None

    def shutdown(self, wait: bool = True, cancel_futures: bool = False) -> None:
        return None

    def submit(self, fn: Any, *args: Any) -> Future[Any]:
        type(self).submits += 1
        if type(self).submits == 2:
            raise BrokenProcessPool("a child process terminated abruptly")
        future: Future[Any] = Future()
        future.set_result(fn(*args))
        return future


def test_a_pool_broken_at_submission_loses_no_trial(
    study: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import gaitfsr.fsr.sweep.executors as executors

    # the cohort's trials run on the one crash-handling pool (WorkerPool)
    monkeypatch.setattr(executors.cf, "ProcessPoolExecutor", _PoolThatBreaksOnSecondSubmit)
    rows = [r for r in read_manifest(study) if r.participant != "bad"]
    run = run_trials(rows, tmp_path / "out", fake_assess, workers=2)
    assert [r.row.key for r in run.records] == [r.key for r in rows]
    assert all(r.ok for r in run.records)
    assert sorted(_calls(tmp_path / "out")) == sorted(r.key for r in rows)  # none run twice


def test_workers_must_be_positive(study: Path, tmp_path: Path) -> None:
    with pytest.raises(InputError, match="--workers must be >= 1"):
        run_trials(read_manifest(study), tmp_path / "out", fake_assess, workers=0)


def test_run_cohort_writes_a_row_per_trial(study: Path, tmp_path: Path) -> None:
    import csv

    from gaitfsr.pipeline.cohort import run_cohort

    starts: list[int] = []
    result = run_cohort(study, tmp_path / "out", workers=2, fn=fake_assess, on_start=starts.append)
    assert starts == [5]
    with (tmp_path / "out" / "cohort.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    assert [r["participant"] for r in rows] == ["p1", "p1", "bad", "p2", "p3"]
    assert rows[2]["status"] == "failed" and "LHEE" in rows[2]["error"]
    assert rows[2]["label"] == ""  # a failed trial has no measures, not zeros
    assert rows[3]["label"] == "p2/high" and float(rows[3]["height_m"]) == 1.80
    assert result.exit_code == 2
    payload = result.to_dict()
    assert payload["n_trials"] == 5 and payload["n_ok"] == 4
    assert payload["failed"][0]["trial"] == rows[2]["trial"]
    assert "4/5 trials assessed" in result.text_summary()


TABLE4_NAMES = ("M_L_avg", "M_U_avg", "M_L_neg_pct", "M_U_neg_pct", "M_neg_pct")
REFERENCE_NAMES = ("b_min_avg_m", "GCT_nMAD_pct", "GCT_MAD_s", "SPP_nMAD_pct", "SPP_MAD_pct")


def fake_measures(row: ManifestRow, trial_dir: Path) -> dict[str, Any]:
    """Measures that rise with the participant number k; M_U_avg falls; GCT unavailable."""
    k = float(row.participant.lstrip("p"))
    values: dict[str, Any] = {name: k for name in TABLE4_NAMES}
    values["M_U_avg"] = -k
    values.update({name: 10.0 * k**2 for name in REFERENCE_NAMES})
    values["GCT_MAD_s"] = None  # unavailable (e.g. fewer than 3 strides)
    return values


def test_correlations_in_table4_layout(tmp_path: Path) -> None:
    import csv

    from gaitfsr.pipeline.cohort import run_cohort

    names = [f"p{k}_{c}.c3d" for k in range(1, 5) for c in ("low", "high")]
    _write_trials(tmp_path / "study", names)
    lines = [
        f"p{k},{'disabled' if k == 4 else 'non-disabled'},{c},p{k}_{c}.c3d,,"
        for k in range(1, 5)
        for c in ("low", "high")
    ]
    result = run_cohort(_manifest(tmp_path, lines), tmp_path / "out", workers=1, fn=fake_measures)
    with result.files["correlations"].open() as handle:
        table = list(csv.reader(handle))
    assert table[0] == ["measure", "condition", *REFERENCE_NAMES]
    assert [r[:2] for r in table[1:]] == [[m, c] for m in TABLE4_NAMES for c in ("Lp", "Hp")]
    by_key = {(r[0], r[1]): dict(zip(REFERENCE_NAMES, r[2:], strict=True)) for r in table[1:]}
    assert by_key[("M_L_avg", "Lp")]["b_min_avg_m"] == "1.00(0.00)"
    assert by_key[("M_U_avg", "Hp")]["SPP_MAD_pct"] == "-1.00(0.00)"
    assert by_key[("M_L_avg", "Lp")]["GCT_MAD_s"] == "n/a (n=0)"
    assert result.exit_code == 0
    # the Fig. 12-style figure: one panel per measure, both conditions' points drawn
    import matplotlib.image as mpimg

    pixels = mpimg.imread(result.files["figure"])
    assert pixels.shape[0] > 300 and pixels.shape[1] > 800 and pixels.std() > 0.05


def test_a_record_made_with_other_settings_is_recomputed(study: Path, tmp_path: Path) -> None:
    """``settings(row)`` (what the trial function computes with: FSR source, formulation,
    toe-off state) is part of the record's fingerprint."""
    rows = [r for r in read_manifest(study) if r.participant in ("p1", "p2")]
    out = tmp_path / "out"

    def settings(value: float):  # type: ignore[no-untyped-def]
        return lambda row: {"formulation": {"friction_coefficient": value}, "who": row.key}

    run_trials(rows, out, fake_assess, workers=1, settings=settings(0.8))
    again = run_trials(rows, out, fake_assess, workers=1, settings=settings(0.8))
    assert all(r.reused for r in again.records)
    other = run_trials(rows, out, fake_assess, workers=1, settings=settings(0.6))
    assert not any(r.reused for r in other.records)


def fake_named(row: ManifestRow, trial_dir: Path) -> dict[str, Any]:
    """fake_measures, plus what perturbation the runner passed on for the trial."""
    values = fake_measures(row, trial_dir)
    named = row.perturbation
    values["named_kind"] = "" if named is None else named.kind.value
    values["named_frequency_hz"] = None if named is None else named.frequency_hz
    values["named_amplitude_m"] = None if named is None else named.amplitude_m
    return values


def test_a_study_with_its_own_groups_and_conditions(tmp_path: Path) -> None:
    import csv

    from gaitfsr.pipeline.cohort import run_cohort

    conditions = {"level": "none", "slip": "vertical 3Hz 2cm", "lateral 2 cm": ""}
    names = [f"p{k}_{i}.c3d" for k in range(1, 5) for i in range(len(conditions))]
    _write_trials(tmp_path / "study", names)
    lines = [
        f"p{k},{'stroke' if k == 4 else 'older adults'},{c},p{k}_{i}.c3d,,,{pert}"
        for k in range(1, 5)
        for i, (c, pert) in enumerate(conditions.items())
    ]
    header = HEADER.replace("\n", ",perturbation\n")
    manifest = _manifest(tmp_path, lines, header=header)
    rows = read_manifest(manifest)
    assert {r.group for r in rows} == {"older adults", "stroke"}
    assert rows[1].perturbation is not None and rows[1].perturbation.amplitude_m == 0.02
    assert rows[2].perturbation is None  # empty: detected from the platform markers
    result = run_cohort(manifest, tmp_path / "out", workers=1, fn=fake_named)
    assert result.exit_code == 0
    with result.files["correlations"].open() as handle:
        table = list(csv.reader(handle))
    # one block of rows per condition label, in the manifest's order
    assert [r[:2] for r in table[1:]] == [[m, c] for m in TABLE4_NAMES for c in conditions]
    assert table[1][2] == "1.00(0.00)"  # M_L_avg vs b_min_avg_m among participants, level
    with result.files["cohort"].open() as handle:
        cohort = list(csv.DictReader(handle))
    slip = [r for r in cohort if r["condition"] == "slip"]
    assert {(r["named_kind"], r["named_frequency_hz"]) for r in slip} == {("vertical", "3.0")}
    assert {r["named_kind"] for r in cohort if r["condition"] == "level"} == {"none"}
    assert result.to_dict()["groups"] == {"older adults": 9, "stroke": 3}
    assert "conditions: level (4), slip (4), lateral 2 cm (4)" in result.text_summary()
    import matplotlib.image as mpimg

    assert mpimg.imread(result.files["figure"]).std() > 0.05


def test_the_thesis_labels_keep_table4s_order_in_any_spelling(tmp_path: Path) -> None:
    import csv

    from gaitfsr.pipeline.cohort import run_cohort

    names = [f"p{k}_{c}.c3d" for k in range(1, 5) for c in ("Hp", "Lp")]
    _write_trials(tmp_path / "study", names)
    lines = [f"p{k},Disabled,{c},p{k}_{c}.c3d,," for k in range(1, 5) for c in ("Hp", "Lp")]
    result = run_cohort(_manifest(tmp_path, lines), tmp_path / "out", workers=1, fn=fake_measures)
    with result.files["correlations"].open() as handle:
        table = list(csv.reader(handle))
    assert [r[1] for r in table[1:3]] == ["Lp", "Hp"]  # low first, however listed
    assert {r.row.condition for r in result.run.records} == {"low", "high"}
    assert {r.row.group for r in result.run.records} == {"disabled"}
