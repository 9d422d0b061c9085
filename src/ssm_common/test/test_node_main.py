"""``node_main``: the nodes' ``main()`` shell, its exit codes, messages and clean-up (rclpy's context faked)."""

from __future__ import annotations

import pytest

node_main = pytest.importorskip("ssm_common.node_main")


class FakeNode:
    def __init__(self, log: list[str]) -> None:
        self.log = log

    def destroy_node(self) -> None:
        self.log.append("destroy")


@pytest.fixture
def log(monkeypatch: pytest.MonkeyPatch) -> list[str]:
    events: list[str] = []
    state = {"ok": False}

    def init(**kwargs) -> None:
        state["ok"] = True
        events.append("init")

    def shutdown() -> None:
        state["ok"] = False
        events.append("shutdown")

    monkeypatch.setattr(node_main.rclpy, "init", init)
    monkeypatch.setattr(node_main.rclpy, "ok", lambda: state["ok"])
    monkeypatch.setattr(node_main.rclpy, "shutdown", shutdown)
    events.append(state)  # type: ignore[arg-type]  # the context's state, for the tests that shut it down
    return events


def _raise(exc: BaseException):
    raise exc


def test_run_returns_its_code_and_cleans_up(log) -> None:
    code = node_main.run_node(
        "n", [], lambda: FakeNode(log), lambda node: 3, finish=lambda n: log.append("finish")
    )
    assert code == 3 and log[1:] == ["init", "finish", "destroy", "shutdown"]


def test_start_failure_prints_and_exits_2_without_a_node(log, capsys) -> None:
    code = node_main.run_node(
        "n", [], lambda: _raise(OSError("no\n  camera")), lambda node: 0,
        start_failures=[(OSError, lambda exc: f"cannot start: {node_main.one_line(exc)}")],
    )  # fmt: skip
    assert code == 2 and capsys.readouterr().err == "n: cannot start: no camera\n"
    assert log[1:] == ["init", "shutdown"]


def test_failures_in_order_interrupts_end_normally_others_raise(log, capsys) -> None:
    table = [(KeyError, lambda exc: "first"), (LookupError, str)]
    code = node_main.run_node(
        "n", [], lambda: FakeNode(log), lambda node: _raise(KeyError("k")), failures=table
    )
    assert code == 2 and capsys.readouterr().err == "n: first\n"
    assert node_main.run_node("n", [], lambda: FakeNode(log), lambda node: _raise(KeyboardInterrupt())) == 0
    with pytest.raises(ValueError):
        node_main.run_node("n", [], lambda: FakeNode(log), lambda node: _raise(ValueError()), failures=table)
    assert log[1:] == ["init", "destroy", "shutdown"] * 3


def test_ended_by_shutdown_only_once_the_context_is_shut_down(log) -> None:
    state = log[0]

    def shut_then_raise(node):
        state["ok"] = False
        raise RuntimeError("taking a message")

    ended = (RuntimeError,)
    assert node_main.run_node("n", [], lambda: FakeNode(log), shut_then_raise, ended_by_shutdown=ended) == 0
    assert node_main.run_node("n", [], lambda: FakeNode(log), shut_then_raise) == 0  # the default: any node
    with pytest.raises(RuntimeError):
        node_main.run_node(
            "n", [], lambda: FakeNode(log), lambda n: _raise(RuntimeError()), ended_by_shutdown=ended
        )
