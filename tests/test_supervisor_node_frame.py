"""The supervisor node with ``timing.trigger: frame`` (ssm_supervisor.cycle_trigger) over DDS.

In real time (the trigger's only clock): every skeleton frame gets a cycle of its own, and without frames the
deadline timer goes on cycling. No assertion on wall-clock speed: frames are sent far apart (many deadlines
each), and what is checked is which frames the cycles used. In sim time the node refuses the trigger.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from ssm_common.ros_time import stamp_to_s

ROOT = Path(__file__).resolve().parent.parent
PARAMS = ROOT / "src/ssm_bringup/config/optimal.yaml"
SUPERVISOR = str(Path(sys.executable).parent / "supervisor")
FRAME = ("-p", "timing.trigger:=frame")
FRAMES = 5
FRAME_SPACING_S = 0.3  # about 8 deadlines (35 ms) between two frames


def test_sim_time_refuses_the_frame_trigger(processes) -> None:
    proc = processes.start(
        SUPERVISOR, "--ros-args", "--params-file", str(PARAMS), "-p", "use_sim_time:=true", *FRAME,
        name="supervisor_frame_sim",
    )  # fmt: skip
    assert proc.wait(timeout=60) == 2
    out = processes.output(proc).strip()
    assert "timing.trigger" in out and "Traceback" not in out and len(out.splitlines()) == 1, out


@pytest.mark.ros
def test_every_frame_gets_a_cycle_and_the_deadline_cycles_between(ros_node, spin, processes) -> None:
    from ssm_interfaces.msg import SafetyStatus, Skeletons

    statuses: list = []
    ros_node.create_subscription(SafetyStatus, "/ssm/status", statuses.append, 100)
    pub = ros_node.create_publisher(Skeletons, "/human/skeletons", 10)
    proc = processes.start(
        SUPERVISOR, "--ros-args", "--params-file", str(PARAMS), *FRAME, name="supervisor_frame"
    )
    assert spin(ros_node, lambda: proc.poll() is not None or len(statuses) >= 3, 60.0), processes.output(proc)
    assert proc.poll() is None, processes.output(proc)
    sent = []
    for _ in range(FRAMES):
        msg = Skeletons()  # nobody in view, stamped with its capture time (now)
        msg.header.frame_id = "panda_link0"
        msg.header.stamp = ros_node.get_clock().now().to_msg()
        sent.append(stamp_to_s(msg.header.stamp))
        before = len(statuses)
        pub.publish(msg)
        assert spin(
            ros_node, lambda b=before: len(statuses) >= b + 3, 30.0
        )  # the frame's and deadline cycles
        spin(ros_node, lambda: False, FRAME_SPACING_S)
    assert proc.poll() is None, processes.output(proc)
    used = {
        round(stamp_to_s(s.header.stamp) - s.skeleton_age_ms * 1e-3, 4)
        for s in statuses
        if s.skeleton_age_ms == s.skeleton_age_ms  # not NaN: a skeleton was there
    }
    assert {round(t, 4) for t in sent} <= used, (sent, sorted(used))
    without = [s for s in statuses if stamp_to_s(s.header.stamp) > sent[-1]]
    assert len(without) > FRAMES  # cycles go on without frames (the deadline)
    assert "no joint state received" in statuses[-1].reason  # no robot here: every cycle is a fault
