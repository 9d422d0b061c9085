"""The ``tracker`` node: publishes ``ssm_interfaces/Skeletons`` in panda_link0 at the camera rate.

A thin shell over ``human_tracker.sources``: a timer on the node clock (so sim time works) asks the source
for the latest frame at (now - start) and publishes it on ``/human/skeletons`` with header.stamp = the
frame's capture time and a confidence per keypoint (0 where a keypoint is missing or invalid, position
NaN); optionally a MarkerArray of the skeletons on ``/human/markers``. The start is the first tick's time
rounded down to a multiple of the camera period, so frames are stamped k / rate_hz on the node clock and
every tick of the timer (whose ticks are at those multiples too in sim time) publishes a new frame: in a
sim-time cell the simulated robot can then wait for the frame of its current time (lockstep).

    ros2 run human_tracker tracker                          # the defaults of data/tracker.yaml
    ros2 run human_tracker tracker --ros-args -p source:=synthetic -p participant:=3 -p path:=test_B
    tracker --help                                          # the parameters, in the project's venv

Parameters: ``tracker_params.TrackerParams`` (the pattern of ``ssm_common.node_params``): without a
params file the packaged ``data/tracker.yaml``, ``-p`` on top; a params file must give every parameter. A
missing or invalid parameter, or a source that cannot be built (missing or corrupt recording), makes the
node exit with status 2 and a line naming it; callbacks never raise (a failing frame is logged and not published, so the
supervisor sees the skeletons stop and stops the robot).
"""

from __future__ import annotations

import math
import sys

import rclpy
from builtin_interfaces.msg import Duration, Time
from geometry_msgs.msg import Point
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from ssm_interfaces.msg import Skeleton, Skeletons
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from human_tracker.frames import SkeletonFrame
from human_tracker.tracker_params import NODE_NAME, TrackerParams, build_source, default_params, tracker_file
from ssm_common.node_main import one_line, run_node
from ssm_common.node_params import ParameterError, declare_parameters, help_lines, wants_help
from ssm_common.ros_time import s_to_stamp
from ssm_supervisor import topics
from ssm_supervisor.keypoints import KEYPOINT_INDEX, KEYPOINT_NAMES

GRID_EPS = 1e-4  # [camera periods]: a timer tick a few ns before its frame's time still takes that frame
WARN_THROTTLE_S = 2.0
MARKER_LIFETIME_S = 0.2
_K = KEYPOINT_INDEX
BONES = (  # COCO-18 limbs (OpenPose pairs)
    ("neck", "right_shoulder"), ("right_shoulder", "right_elbow"), ("right_elbow", "right_wrist"),
    ("neck", "left_shoulder"), ("left_shoulder", "left_elbow"), ("left_elbow", "left_wrist"),
    ("neck", "right_hip"), ("right_hip", "right_knee"), ("right_knee", "right_ankle"),
    ("neck", "left_hip"), ("left_hip", "left_knee"), ("left_knee", "left_ankle"),
    ("neck", "nose"), ("nose", "right_eye"), ("right_eye", "right_ear"), ("nose", "left_eye"),
    ("left_eye", "left_ear"),
)  # fmt: skip

HELP = """tracker: publishes ssm_interfaces/Skeletons (frame panda_link0) on {sk} at the camera rate,
and optionally visualization_msgs/MarkerArray on {mk}.

usage: tracker [--help] [--ros-args [--params-file FILE] [-p name:=value ...]]

Without a params file the defaults below are used (data/tracker.yaml, each with its source); a params file
must give every parameter. A missing or invalid one: a line naming it, exit status 2.

parameters (name, type, default, meaning):
{params}
"""


def skeletons_msg(frame: SkeletonFrame, stamp: Time) -> Skeletons:
    """Skeletons message of a frame (NaN positions where the confidence is 0; the bounds and cameras of a
    fused skeleton, none for a single-camera or recorded source without them)."""
    msg = Skeletons()
    msg.header.stamp = stamp
    msg.header.frame_id = frame.frame_id
    for p in frame.people:
        sk = Skeleton()
        sk.header = msg.header
        sk.person_id = int(p.person_id)
        sk.keypoint_names = list(KEYPOINT_NAMES)
        sk.keypoints = [Point(x=float(k[0]), y=float(k[1]), z=float(k[2])) for k in p.keypoints_m]
        sk.confidence = [float(c) for c in p.confidence]
        if p.position_uncertainty_m is not None:  # the per-keypoint bound (several cameras, issue 24)
            sk.position_uncertainty_m = [float(u) for u in p.position_uncertainty_m]
        sk.cameras = list(p.cameras)
        msg.skeletons.append(sk)
    return msg


def skeleton_markers(frame: SkeletonFrame, stamp: Time) -> MarkerArray:
    """Keypoints (spheres, red -> green with confidence) and bones (lines) of every person."""
    out = MarkerArray()
    life = Duration(sec=0, nanosec=int(MARKER_LIFETIME_S * 1e9))
    for p in frame.people:
        ok = p.confidence > 0
        pts = Marker(type=Marker.SPHERE_LIST, action=Marker.ADD, ns="keypoints", id=2 * int(p.person_id))
        bones = Marker(type=Marker.LINE_LIST, action=Marker.ADD, ns="bones", id=2 * int(p.person_id) + 1)
        for m in (pts, bones):
            m.header.stamp = stamp
            m.header.frame_id = frame.frame_id
            m.pose.orientation.w = 1.0
            m.lifetime = life
        pts.scale.x = pts.scale.y = pts.scale.z = 0.05
        bones.scale.x = 0.015
        bones.color = ColorRGBA(r=0.2, g=0.6, b=1.0, a=0.9)
        for k in range(len(p.confidence)):
            if ok[k]:
                x, y, z = (float(v) for v in p.keypoints_m[k])
                pts.points.append(Point(x=x, y=y, z=z))
                c = float(p.confidence[k])
                pts.colors.append(ColorRGBA(r=1.0 - c, g=c, b=0.1, a=0.9))
        for a, b in BONES:
            if ok[_K[a]] and ok[_K[b]]:
                for k in (_K[a], _K[b]):
                    x, y, z = (float(v) for v in p.keypoints_m[k])
                    bones.points.append(Point(x=x, y=y, z=z))
        out.markers += [pts, bones]
    return out


class TrackerNode(Node):
    def __init__(self, argv: list[str] | None = None, **node_kwargs):
        super().__init__(NODE_NAME, **node_kwargs)
        self.params = declare_parameters(self, TrackerParams, tracker_file(), NODE_NAME, argv)
        self.source = build_source(self.params)
        for note in self.source.notes:
            self.get_logger().warning(note)
        qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        self.pub = self.create_publisher(Skeletons, topics.SKELETONS, qos)
        self.marker_pub = self.create_publisher(MarkerArray, topics.SKELETON_MARKERS, 10)
        self._t0_s: float | None = None
        self._last_index: int | None = None
        self._stopped = False
        self._ended = False
        self._last_warn: dict[str, float] = {}
        self.published = 0
        self.create_timer(1.0 / self.params.rate_hz, self._on_timer)
        p = self.params
        what = f"participant {p.participant} on {p.path}" if p.source == "synthetic" else p.file
        self.get_logger().info(
            f"tracker: source {p.source} ({what}), camera pipeline {p.camera_pipeline}, {p.rate_hz:.1f} Hz"
            f" on {topics.SKELETONS}"
        )

    def _warn(self, key: str, text: str, now_s: float) -> None:
        if now_s - self._last_warn.get(key, -math.inf) >= WARN_THROTTLE_S:
            self._last_warn[key] = now_s
            self.get_logger().warning(text)

    def _on_timer(self) -> None:
        try:
            self._tick()
        except Exception as exc:  # never raise from a callback: log, publish nothing
            now_s = self.get_clock().now().nanoseconds * 1e-9
            self._warn("error", f"tracker: frame not published: {type(exc).__name__}: {exc}", now_s)

    def _tick(self) -> None:
        now_ns = self.get_clock().now().nanoseconds
        if now_ns == 0:  # sim time without /clock yet
            return
        now_s = now_ns * 1e-9
        if self._t0_s is None:  # frames on the clock's grid of camera periods (module docstring)
            self._t0_s = math.floor(now_s * self.params.rate_hz + GRID_EPS) / self.params.rate_hz
        elapsed = now_s - self._t0_s + GRID_EPS / self.params.rate_hz
        if self.params.stop_publishing_after_s >= 0 and elapsed >= self.params.stop_publishing_after_s:
            if not self._stopped:
                self._stopped = True
                after = self.params.stop_publishing_after_s
                self.get_logger().warning(f"tracker: fault injection: stopped publishing after {after} s")
            return
        frame = self.source.frame_at(elapsed)
        if frame is None:
            if self.source.frame_count is not None and not self._ended and elapsed > 0:
                self._ended = True
                self.get_logger().warning("tracker: end of the recording (loop is false): no more skeletons")
            return
        if frame.index == self._last_index:
            return
        self._last_index = frame.index
        stamp = s_to_stamp(self._t0_s + frame.t_s, Time)
        self.pub.publish(skeletons_msg(frame, stamp))
        self.published += 1
        if self.params.publish_markers:
            self.marker_pub.publish(skeleton_markers(frame, stamp))
        bad = frame.invalid_counts()
        bad.pop("occluded", None)
        if bad or frame.diagnostics:
            text = ", ".join(f"{k} {v}" for k, v in sorted(bad.items()))
            self._warn(
                "keypoints",
                f"tracker: keypoints with confidence 0: {text} {' '.join(frame.diagnostics)}",
                now_s,
            )


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv if argv is None else argv)
    if wants_help(argv):
        lines = help_lines(TrackerParams, default_params())
        print(HELP.format(sk=topics.SKELETONS, mk=topics.SKELETON_MARKERS, params="\n".join(lines)))
        return 0
    return run_node(
        "tracker",
        argv,
        lambda: TrackerNode(argv),
        rclpy.spin,
        start_failures=[
            (ParameterError, lambda exc: f"invalid parameters: {exc}"),
            # sources, recordings: say why and exit
            (Exception, lambda exc: f"cannot start: {one_line(exc)}"),
        ],
    )


if __name__ == "__main__":
    raise SystemExit(main())
