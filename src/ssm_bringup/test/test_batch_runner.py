"""The batch runner: local and Ray give the same study, a killed study resumes to the same results, a run
that raises is recorded and the others go on, a lost backend leaves a resumable results file."""

from __future__ import annotations

import json
import signal
import sys
import time
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))
from batch_fixtures import crash_or_double, double, raise_or_double, ray_processes
from study_fixtures import short_task

from ssm_bringup.batch_run import RunSpec, run_one
from ssm_bringup.batch_runner import (
    RAY_LOOPBACK_ENV,
    RESULTS_FILE,
    BatchError,
    BatchInterrupted,
    run_batch,
    spec_json,
    spec_key,
)
from ssm_bringup.study import main

RUNS = 6  # 2 participants x the paper's three approaches of Test A
RAY_SHUTDOWN_WAIT_S = 20.0  # Ray's processes exit asynchronously after ray.shutdown()


def study_args(task: str, out: Path) -> list[str]:
    """The 6-run study on the one-cycle Test A task ``task``, runs capped at 12 s of sim time."""
    return [
        "--participants",
        "2",
        "--tests",
        "A",
        "--out",
        str(out),
        "--jobs",
        "2",
        "--quiet",
        "--no-report",
        "--max-time",
        "12",
        "--task-file",
        f"A={task}",
        "--approaches",
        "1",
        "2",
        "3",
    ]


def deterministic(results: dict) -> dict:
    """A results.json without its wall-clock parts (the runs' timing, the study's timing and command)."""
    runs = [{k: v for k, v in r.items() if k != "timing"} for r in results["runs"]]
    return {
        "runs": runs,
        "tests": results["tests"],
        "targets": results["targets"],
        "design": results["design"],
    }


@pytest.fixture(scope="module")
def task(tmp_path_factory) -> str:
    """The one-cycle Test A task file, the same for every study of this module (it is part of each spec)."""
    return short_task(tmp_path_factory.mktemp("task"), "test_A")


@pytest.fixture(scope="module")
def reference(task, tmp_path_factory) -> dict:
    """The 6-run study, uninterrupted, on the local backend."""
    out = tmp_path_factory.mktemp("reference") / "study"
    assert main(study_args(task, out)) == 0
    return json.loads((out / "results.json").read_text())


def test_local_study_records_every_run(reference):
    assert len(reference["runs"]) == RUNS and reference["timing"]["backend"] == "local"


def test_ray_gives_the_local_results_and_leaves_nothing_running(task, reference, tmp_path, monkeypatch):
    monkeypatch.setenv(*RAY_LOOPBACK_ENV)  # before ray's import: the local instance on 127.0.0.1 only
    ray = pytest.importorskip("ray")
    before = ray_processes()
    out = tmp_path / "ray"
    try:
        assert main([*study_args(task, out), "--backend", "ray"]) == 0  # a local instance, 2 CPUs
    finally:
        if ray.is_initialized():
            ray.shutdown()
    results = json.loads((out / "results.json").read_text())
    assert results["timing"]["backend"] == "ray"
    assert deterministic(results) == deterministic(reference)
    records = [json.loads(line) for line in (out / RESULTS_FILE).read_text().splitlines()]
    assert len(records) == RUNS and {r["meta"]["backend"] for r in records} == {"ray"}
    deadline = time.monotonic() + RAY_SHUTDOWN_WAIT_S
    while ray_processes() - before and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not ray_processes() - before, "Ray processes left running"


def test_killed_study_resumes_to_the_uninterrupted_results(task, reference, tmp_path, processes):
    out = tmp_path / "killed"
    args = study_args(task, out)
    proc = processes.start(sys.executable, "-m", "ssm_bringup.study", *args, name="study")
    file = out / RESULTS_FILE
    deadline = time.monotonic() + 120.0
    while not (file.exists() and file.read_text().count("\n") >= 2) and time.monotonic() < deadline:
        assert proc.poll() is None, processes.output(proc)
        time.sleep(0.02)
    assert processes.stop(proc, signal.SIGKILL) == -signal.SIGKILL  # killed midway, workers with it
    before = file.read_text()
    finished = before.count("\n")
    assert 2 <= finished < RUNS
    file.write_text(before + '{"schema": "ssm_batch_record/1", "key": "torn')  # a kill while writing
    assert main([*args, "--resume"]) == 0
    after = file.read_text()
    assert after.startswith(before)  # the finished runs kept as they were, the torn line cut off
    keys = [json.loads(line)["key"] for line in after.splitlines()]
    assert len(keys) == RUNS == len(set(keys))  # none redone
    resumed = json.loads((out / "results.json").read_text())
    assert deterministic(resumed) == deterministic(reference)


def test_a_run_that_raises_is_recorded_and_the_rest_go_on(tmp_path):
    good = RunSpec(test="A", approach=1, participant=0, max_time_s=0.3)
    bad = RunSpec(test="A", approach=1, participant=1, task=str(tmp_path / "missing.yaml"), max_time_s=0.3)
    path = tmp_path / RESULTS_FILE
    records = run_batch(run_one, [good, bad, good], jobs=2, results_path=path)
    assert [r.status for r in records] == ["done", "failed", "done"]
    assert records[0] is records[2]  # the same spec runs once
    assert "Traceback" in records[1].error and "missing.yaml" in records[1].error
    assert records[1].spec == spec_json(bad) and records[1].result is None
    stored = [json.loads(line) for line in path.read_text().splitlines()]
    assert [r["status"] for r in stored] == ["done", "failed"] or [r["status"] for r in stored] == [
        "failed",
        "done",
    ]
    assert {r["key"] for r in stored} == {spec_key(good), spec_key(bad)}
    again = run_batch(raise_or_double, [{"x": 1, "fail": True}, {"x": 2}], jobs=1)
    assert [r.status for r in again] == ["failed", "done"] and again[1].result == {"x2": 4}
    assert "failed on purpose" in again[0].error


def test_lost_workers_leave_a_resumable_file(tmp_path):
    path = tmp_path / RESULTS_FILE
    specs = [{"x": i, "crash": i == 3} for i in range(6)]
    with pytest.raises(BatchInterrupted):
        run_batch(crash_or_double, specs, jobs=2, results_path=path)
    lines = path.read_text().splitlines() if path.exists() else []
    assert all(json.loads(line)["status"] == "done" for line in lines)  # whole lines only
    records = run_batch(double, specs, jobs=2, results_path=path, resume=True)
    assert [r.result for r in records] == [{"x2": 2 * i} for i in range(6)]
    assert [r.resumed for r in records].count(True) == len(lines)  # finished runs are not redone
    assert len(path.read_text().splitlines()) == len(specs)


def test_bad_options():
    with pytest.raises(BatchError, match="backend"):
        run_batch(double, [{"x": 1}], backend="cluster")
    with pytest.raises(BatchError, match="address"):
        run_batch(double, [{"x": 1}], address="auto")
    with pytest.raises(BatchError, match="JSON"):
        run_batch(double, [{"x": object()}])


def test_study_cli_rejects_bad_runner_options(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--out", str(tmp_path), "--address", "auto"])
    assert exc.value.code == 2 and "--backend ray" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exc:
        main(["--out", str(tmp_path), "--backend", "slurm"])
    assert exc.value.code == 2


def test_study_with_a_failing_run_reports_it_and_the_others(task, tmp_path, monkeypatch, capsys):
    import ssm_bringup.study as study

    def flaky(spec):
        if spec.participant == 1:
            raise RuntimeError("participant 1 broke")
        return run_one(spec)

    monkeypatch.setattr(study, "run_one", flaky)  # jobs 1: runs in this process
    out = tmp_path / "flaky"
    args = [*study_args(task, out), "--jobs", "1", "--approaches", "1"]
    assert main(args) == 1
    results = json.loads((out / "results.json").read_text())
    assert [r["spec"]["participant"] for r in results["runs"]] == [0]
    (failed,) = results["failed_runs"]
    assert failed["spec"]["participant"] == 1 and "participant 1 broke" in failed["error"]
    assert "FAILED A/A1/P01" in capsys.readouterr().err
