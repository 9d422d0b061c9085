"""Cheap checks of the supervisor's serialized inputs, before anything is converted (pure: no rclpy).

The node takes every input serialized (CDR bytes) and asks these functions, in the subscription
callback, whether a message may be deserialized at all: a Skeletons message with 500 people or 10,000
keypoints, a JointState with a million joints or a reference window of a hundred thousand points would
otherwise cost the executor (and so the cycle) hundreds of milliseconds to deserialize and convert. Each
check walks only the sequence lengths of the CDR layout (strings and arrays are skipped by their length, not
read; none may be longer than ``MAX_STRING_BYTES``) and stops at the first length over its limit, so its
cost, and the size of a message that passes, are bounded by the limits, not by the message: at most
``max_skeleton_people`` x (``max_skeleton_keypoints`` x 2 + 8) length words for a Skeletons message.

Every check returns a reason ("" when the message passes) that the node installs as the input's error;
the cycle then faults with it (``malformed skeleton: 500 people in one message (limit 16)``). The limits
are node parameters (``InputLimits``, declared by ``node.py`` with their sources).

CDR (XCDR1, as ROS 2 serializes): a 4-byte encapsulation header (byte 1 odd: little-endian), then the
fields, each primitive aligned to its size relative to byte 4; a string is a uint32 length (with the NUL)
and its bytes; a sequence is a uint32 count and its elements.
"""

from __future__ import annotations

from dataclasses import dataclass

from ssm_supervisor.params import ParameterError
from ssm_supervisor.topics import BASE_FRAME

ENCAPSULATION_SIZE = 4
MAX_STRING_BYTES = 256  # frame ids, joint and keypoint names (ROS names: tens of characters); longer: garbage
_DURATION_SIZE = 8  # builtin_interfaces/Duration: int32 sec, uint32 nanosec


@dataclass(frozen=True)
class InputLimits:
    """Largest input message the supervisor converts (node parameters ``max_*``; ``node.py``)."""

    max_skeleton_people: int  # people per Skeletons message
    max_skeleton_keypoints: int  # keypoints (names, points, confidences) per Skeleton
    max_joint_state_joints: int  # names and values per JointState; joint names and values per reference point
    max_reference_points: int  # points of one /panda/reference window; samples of one /panda/scaling_preview

    def __post_init__(self) -> None:
        for name in self.__dataclass_fields__:
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ParameterError(f"{name} must be an integer >= 1 (got {value!r})")


class InputRejected(ValueError):
    """A message over a limit or not of the expected layout; the message is the reason."""


class _LengthWalker:
    """Reads the length words of a CDR message and skips everything else (``InputRejected`` if short)."""

    def __init__(self, data: bytes) -> None:
        if len(data) < ENCAPSULATION_SIZE or data[0] != 0:
            raise InputRejected(f"not a CDR message ({len(data)} bytes)")
        self.data, self.pos, self.order = data, ENCAPSULATION_SIZE, "little" if data[1] & 1 else "big"

    def skip(self, n_bytes: int, align: int = 1) -> None:
        """Skip ``n_bytes`` after aligning to ``align`` (relative to the payload start)."""
        self.pos += -(self.pos - ENCAPSULATION_SIZE) % align
        if self.pos + n_bytes > len(self.data):
            raise InputRejected(f"truncated CDR: {len(self.data)} bytes, needs {self.pos + n_bytes}")
        self.pos += n_bytes

    def u32(self) -> int:
        self.skip(4, 4)
        return int.from_bytes(self.data[self.pos - 4 : self.pos], self.order)

    def count(self, limit: int, what: str) -> int:
        """A sequence length; ``InputRejected`` naming ``what`` when it is over ``limit``."""
        n = self.u32()
        if n > limit:
            raise InputRejected(f"{what}: {n} (limit {limit})")
        return n

    def skip_string(self) -> None:
        n = self.u32()
        if n > MAX_STRING_BYTES:
            raise InputRejected(f"string of {n} bytes (limit {MAX_STRING_BYTES})")
        self.skip(n)

    def skip_header(self) -> None:
        """std_msgs/Header: stamp (int32, uint32) and frame_id."""
        self.skip(8, 4)
        self.skip_string()

    def skip_sequence(self, limit: int, what: str, element_size: int) -> None:
        """A sequence of fixed-size primitives (or structs of them, aligned to ``element_size`` <= 8)."""
        n = self.count(limit, what)
        if n:
            self.skip(n * element_size, min(element_size, 8))


def _checked(walk) -> str:
    """The reason ``walk()`` rejects the message, or "" when it passes."""
    try:
        walk()
    except InputRejected as exc:
        return str(exc)
    return ""


def skeletons_error(data: bytes, limits: InputLimits) -> str:
    """Why a serialized ssm_interfaces/Skeletons must not be converted ("" if it may): more people than
    ``max_skeleton_people``, a person with more keypoint names, points or confidences than
    ``max_skeleton_keypoints``, or bytes too short for the lengths they declare."""

    def walk() -> None:
        cur = _LengthWalker(data)
        cur.skip_header()
        people = cur.count(limits.max_skeleton_people, "people in one message")
        for person in range(people):
            cur.skip_header()
            cur.skip(4, 4)  # person_id
            for _ in range(cur.count(limits.max_skeleton_keypoints, f"keypoint names of person {person}")):
                cur.skip_string()
            cur.skip_sequence(
                limits.max_skeleton_keypoints, f"keypoints of person {person}", 24
            )  # Point: 3 float64
            cur.skip_sequence(limits.max_skeleton_keypoints, f"confidences of person {person}", 4)
            cur.skip_sequence(limits.max_skeleton_keypoints, f"keypoint bounds of person {person}", 4)
            for _ in range(cur.count(limits.max_skeleton_keypoints, f"camera names of person {person}")):
                cur.skip_string()

    return _checked(walk)


def joint_state_error(data: bytes, limits: InputLimits) -> str:
    """Why a serialized sensor_msgs/JointState must not be converted ("" if it may): more names or values
    than ``max_joint_state_joints``, or bytes too short for their lengths."""

    def walk() -> None:
        cur = _LengthWalker(data)
        cur.skip_header()
        for _ in range(cur.count(limits.max_joint_state_joints, "joint names")):
            cur.skip_string()
        for field in ("positions", "velocities", "efforts"):
            cur.skip_sequence(limits.max_joint_state_joints, f"joint {field}", 8)

    return _checked(walk)


def reference_point_bytes(max_joints: int) -> int:
    """Upper bound of one serialized JointTrajectoryPoint of at most ``max_joints`` values per array: four
    float64 sequences (count, padding to 8, values) and a Duration (with its alignment)."""
    return 4 * (4 + 4 + 8 * max_joints) + 4 + _DURATION_SIZE


def reference_error(data: bytes, limits: InputLimits) -> str:
    """Why a serialized trajectory_msgs/JointTrajectory (the executor's reference window) must not be
    converted ("" if it may): more joint names than ``max_joint_state_joints``, more points than
    ``max_reference_points``, or more bytes after the point count than that many points of
    ``max_joint_state_joints`` values can take (``reference_point_bytes``: checked by size, so the cost does
    not grow with the points)."""

    def walk() -> None:
        cur = _LengthWalker(data)
        cur.skip_header()
        for _ in range(cur.count(limits.max_joint_state_joints, "reference joint names")):
            cur.skip_string()
        points = cur.count(limits.max_reference_points, "reference points")
        largest = points * reference_point_bytes(limits.max_joint_state_joints)
        if len(data) - cur.pos > largest:
            raise InputRejected(
                f"reference of {points} points takes {len(data) - cur.pos} bytes, more than "
                f"{largest} bytes ({limits.max_joint_state_joints} joints per point)"
            )

    return _checked(walk)


_TRANSITION_SIZE = 10 * 8  # ssm_interfaces/AlphaTransition: 10 float64 (4 scalars, 6 coefficients)


def scaling_preview_error(data: bytes, limits: InputLimits) -> str:
    """Why a serialized ssm_interfaces/ScalingPreview must not be converted ("" if it may): more path
    samples than ``max_reference_points`` (the robot sends a handful: the task's knots in the horizon), more
    values than ``max_joint_state_joints`` per sample in q, dq_ds or d2q_ds2, or bytes too short for their lengths."""

    def walk() -> None:
        cur = _LengthWalker(data)
        cur.skip_header()
        cur.skip(1)  # running
        cur.skip(8, 4)  # status_stamp: builtin_interfaces/Time
        cur.skip(_TRANSITION_SIZE, 8)  # schedule
        cur.skip(1)  # has_previous
        cur.skip(_TRANSITION_SIZE, 8)  # previous
        cur.skip(1)  # path_ends
        cur.skip_sequence(limits.max_reference_points, "scaling preview samples", 8)
        for field in ("q", "dq_ds", "d2q_ds2"):
            cur.skip_sequence(
                limits.max_joint_state_joints * limits.max_reference_points,
                f"scaling preview {field} values",
                8,
            )

    return _checked(walk)


def frame_error(frame_id: str, expected: str = BASE_FRAME) -> str:
    """Why keypoints given in ``frame_id`` must not be used ("" if it is ``expected``): the supervisor
    compares them with the robot's capsules in the base frame and transforms nothing."""
    if frame_id == expected:
        return ""
    return f"frame {frame_id[:64]!r} is not {expected!r}"


def undecodable_error(n_bytes: int) -> str:
    """The reason for a message that passed the length checks but does not deserialize. It names no DDS
    error text: the DDS layer's error state may still hold another topic's error (``node.py``)."""
    return f"undecodable CDR ({n_bytes} bytes)"
