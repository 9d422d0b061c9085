"""A bag with undecodable messages (corrupted by a publisher): skipped, counted, metrics from the rest."""

from __future__ import annotations

import json
import sys
import warnings
from pathlib import Path

import pytest

from fluency_logger.bag_reader import read_bag
from fluency_logger.bag_writer import BagWriter
from fluency_logger.metrics import compute_metrics, metric_lines
from fluency_logger.metrics_cli import main

sys.path.insert(0, str(Path(__file__).parent))
import logger_messages as lm
from logger_runs import write_ten_second_run

PERSON = ([(2.0, 0.0, 1.0 + 0.01 * k) for k in range(18)], [1.0] * 18)


def _ten_second_bag(folder: Path, more) -> None:
    """The 10 s run of ``logger_runs`` (moves at 0.5 rad/s except [4, 6) s, done at 10 s) with Skeletons;
    ``more(bag, topics, i, stamp)`` writes more at every 2 ms step (``topics``: js, sk, st, ts)."""
    with BagWriter(folder, run_metadata={"approach": "optimal"}) as bag:
        js = bag.add_topic("/joint_states", "sensor_msgs/msg/JointState")
        sk = bag.add_topic("/human/skeletons", "ssm_interfaces/msg/Skeletons")
        st = bag.add_topic("/ssm/status", "ssm_interfaces/msg/SafetyStatus")
        ts = bag.add_topic("/panda/task_status", "ssm_interfaces/msg/TaskStatus")
        write_ten_second_run(bag, js, st, ts, each=lambda i, stamp: more(bag, (js, sk, st, ts), i, stamp))


def _corrupted_bag(folder: Path, corrupt: bool = True) -> None:
    """The 10 s run with Skeletons; with ``corrupt``, undecodable messages among the good ones: 2 JointStates
    (truncated, a huge declared name count), 1 Skeletons, 1 SafetyStatus, 1 TaskStatus."""

    def skeletons_and_corruption(bag, topics, i: int, stamp: int) -> None:
        js, sk, st, ts = topics
        if i % 34 == 0:
            bag.write(sk, lm.skeletons(stamp, [(1, *PERSON)]), stamp)
        if corrupt and i == 5000:
            good = lm.joint_state(stamp, [0] * 7, [0] * 7)
            bag.write(js, good[:23], stamp)  # truncated
            bag.write(js, good[:20] + b"\xff\xff\xff\x7f" + good[24:], stamp)  # 2^31 joint names
            bag.write(sk, lm.skeletons(stamp, [(1, *PERSON)])[:40], stamp)
            bag.write(st, lm.safety_status(stamp)[:30], stamp)
            bag.write(ts, b"\x00\x01\x00\x00\x01", stamp)

    _ten_second_bag(folder, skeletons_and_corruption)


EXPECTED = {"/joint_states": 2, "/human/skeletons": 1, "/ssm/status": 1, "/panda/task_status": 1}


def test_undecodable_messages_are_skipped_and_counted_per_topic(tmp_path: Path) -> None:
    _corrupted_bag(tmp_path / "bad")
    _corrupted_bag(tmp_path / "good", corrupt=False)
    bad, good = read_bag(tmp_path / "bad"), read_bag(tmp_path / "good")
    assert bad.undecodable == EXPECTED and good.undecodable == {}
    assert bad.topics["/joint_states"][1] == len(good.joints) + 2  # the bag holds them; the trace does not
    for name in ("joints", "human", "safety", "task"):
        assert len(getattr(bad, name)) == len(getattr(good, name)), name
    assert (bad.joints.t_s == good.joints.t_s).all()
    metrics, reference = compute_metrics(bad).as_dict(), compute_metrics(good).as_dict()
    assert metrics["undecodable_messages"] == EXPECTED
    assert any("undecodable messages skipped (1 on /human/skeletons" in n for n in metrics["notes"])
    for key in ("t_time_s", "r_idle_pct", "c_act_ws_pct", "r_stops", "min_clearance_m", "completed"):
        assert metrics[key] == pytest.approx(reference[key]), key


def test_cli_reports_the_skipped_messages_and_prints_the_metrics(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    _corrupted_bag(tmp_path / "bad")
    out = tmp_path / "m.json"
    assert main([str(tmp_path / "bad"), "--json", str(out), "--csv", str(tmp_path / "m.csv")]) == 0
    captured = capsys.readouterr()
    header, row = captured.out.splitlines()[:2]
    assert "skipped" in header and row.split()[-1] == "5"
    assert "undecodable messages skipped" in captured.err and "2 on /joint_states" in captured.err
    (metrics,) = json.loads(out.read_text())
    assert metrics["undecodable_messages"] == EXPECTED and metrics["undecodable_total"] == 5
    assert metrics["t_time_s"] == pytest.approx(10.0, abs=1e-6)
    assert "/joint_states=2" in (tmp_path / "m.csv").read_text()


def test_a_fuzzed_bag_gives_its_metrics_without_warnings(tmp_path: Path) -> None:
    """Issue 23's live-cell fuzz: undecodable messages, NaN skeletons and the statuses of the cycles that
    rejected them (faults whose clearance came from garbage): the metrics print, without numpy warnings,
    and the faulted cycles' clearances do not count."""
    nan_person = ([(float("nan"),) * 3] * 18, [1.0] * 18)

    def fuzz(bag, topics, i: int, stamp: int) -> None:
        _, sk, st, _ = topics
        if i % 34 == 0:
            bag.write(sk, lm.skeletons(stamp, [(1, *(nan_person if i % 68 else PERSON))]), stamp)
        if i % 50 == 25:  # a faulted cycle that measured the garbage
            bag.write(st, lm.safety_status(stamp, state=3, min_clearance_m=-0.89), stamp)
        if i % 1000 == 0:
            bag.write(sk, lm.skeletons(stamp, [(1, *PERSON)])[:40], stamp)  # undecodable

    _ten_second_bag(tmp_path / "fuzz", fuzz)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # numpy's "invalid value" warnings fail the test
        metrics = compute_metrics(read_bag(tmp_path / "fuzz")).as_dict()
        printed = "\n".join(metric_lines(metrics))  # what ssm-cell prints after a run
    assert metrics["min_clearance_m"] == pytest.approx(0.3)  # the good cycles' clearance only
    assert metrics["undecodable_messages"] == {"/human/skeletons": 11}
    assert "undecodable messages skipped" in printed and "t_time_s" in printed
