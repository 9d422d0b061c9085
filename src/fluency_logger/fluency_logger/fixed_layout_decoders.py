"""Vectorised decoding of the two high-volume message types of the cell, straight from CDR bytes.

``sensor_msgs/JointState`` at 1 kHz is 600 000 messages in 10 minutes: decoding them one by one with a
generic decoder takes tens of seconds. Its CDR layout (``cdr``) is fixed once ``frame_id`` and the joint
names are fixed::

    [0:4]   encapsulation      [4:8] int32 stamp.sec     [8:12] uint32 stamp.nanosec
    uint32 len + frame_id      uint32 n + n strings (name)
    uint32 n, pad to 8, n float64 (position)     ... velocity ...     ... effort ...

so all messages of a chunk with the same size are stacked into an (n, size) byte matrix, the layout is
parsed once from the first row, every row is checked to have the same structural bytes (lengths, counts,
names; padding is ignored), and stamps and arrays are read as strided numpy views. Rows that differ are
parsed individually, so the result is always exact.

``ssm_interfaces/Skeletons`` (30 Hz, 18 keypoints per person) is parsed per message with a small cursor
(about 10x faster than a generic decoder). Both decoders raise ``cdr.CdrError`` when bytes do not fit the
layout, and the caller then falls back to the generic decoder compiled from the schema (``cdr_decoder``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ssm_common.cdr import ENCAPSULATION_SIZE, CdrCursor, CdrError

JOINT_STATE_TYPE = "sensor_msgs/msg/JointState"
SKELETONS_TYPE = "ssm_interfaces/msg/Skeletons"


@dataclass(frozen=True)
class JointStateLayout:
    """Byte offsets of one JointState serialization (offsets count from the start of the message)."""

    size: int
    names: tuple[str, ...]
    position: tuple[int, int]  # (offset, count)
    velocity: tuple[int, int]
    effort: tuple[int, int]
    structural: np.ndarray  # bool (size,): bytes that must be equal for the layout to hold
    count_words: tuple[int, ...]  # offsets of the velocity and effort count words


def joint_state_layout(data: bytes) -> JointStateLayout:
    """Parse one serialized JointState into its layout; raises CdrError if it is not one."""
    cur = CdrCursor(data)
    structural = np.zeros(len(data), dtype=bool)
    structural[:ENCAPSULATION_SIZE] = True

    def mark(start: int) -> None:
        structural[start : cur.pos] = True

    cur.stamp()
    cur.align(4)
    start = cur.pos
    cur.skip_string()  # frame_id
    mark(start)
    cur.align(4)
    start = cur.pos
    count = cur.u32()
    mark(start)
    names = []
    for _ in range(count):
        cur.align(4)
        start = cur.pos
        names.append(cur.string())
        mark(start)
    arrays = []
    count_words = []
    for _ in range(3):
        cur.align(4)
        start = cur.pos
        count_words.append(start)
        count = cur.u32()
        mark(start)
        if count:
            cur.align(8)
        arrays.append((cur.pos, count))
        cur._need(8 * count)
        cur.pos += 8 * count
    if cur.pos > len(data):
        raise CdrError("JointState truncated")
    return JointStateLayout(
        len(data), tuple(names), arrays[0], arrays[1], arrays[2], structural, tuple(count_words[1:])
    )


@dataclass
class JointStateBlock:
    """Decoded JointStates sharing one joint-name list; ``rows`` index the input messages."""

    rows: np.ndarray
    stamp_ns: np.ndarray  # int64, 0 where unset
    position: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray
    names: tuple[str, ...]


def _f64_block(matrix: np.ndarray, offset_count: tuple[int, int]) -> np.ndarray:
    offset, count = offset_count
    if count == 0:
        return np.zeros((matrix.shape[0], 0))
    return np.ascontiguousarray(matrix[:, offset : offset + 8 * count]).view("<f8").astype(np.float64)


def _stamps(matrix: np.ndarray) -> np.ndarray:
    sec = np.ascontiguousarray(matrix[:, 4:8]).view("<i4").reshape(-1).astype(np.int64)
    nanosec = np.ascontiguousarray(matrix[:, 8:12]).view("<u4").reshape(-1).astype(np.int64)
    return sec * 1_000_000_000 + nanosec


def _decode_matrix(matrix: np.ndarray, layout: JointStateLayout, rows: np.ndarray) -> JointStateBlock:
    return JointStateBlock(
        rows=rows,
        stamp_ns=_stamps(matrix),
        position=_f64_block(matrix, layout.position),
        velocity=_f64_block(matrix, layout.velocity),
        effort=_f64_block(matrix, layout.effort),
        names=layout.names,
    )


def _rows_with_layout(matrix: np.ndarray, layout: JointStateLayout) -> np.ndarray:
    """Bool per row: same structural bytes as ``layout`` (fast contiguous compare, exact mask on misses)."""
    covering_end = max(layout.position[0], 12)
    same = np.ascontiguousarray(matrix[:, :covering_end]).view(f"V{covering_end}").ravel()
    same = same == same[0]
    same &= np.all(matrix[:, :4] == matrix[0, :4], axis=1)
    for word in layout.count_words:
        same &= np.all(matrix[:, word : word + 4] == matrix[0, word : word + 4], axis=1)
    misses = np.nonzero(~same)[0]
    if misses.size:  # padding bytes may differ: check exactly, structural bytes only
        mask = layout.structural
        same[misses] = np.all(matrix[misses][:, mask] == matrix[0, mask], axis=1)
    return same


def decode_joint_states(buffer: np.ndarray, starts: np.ndarray, sizes: np.ndarray) -> list[JointStateBlock]:
    """Decode the JointStates whose bytes are ``buffer[starts[i] : starts[i] + sizes[i]]`` (uint8 buffer)."""
    blocks: list[JointStateBlock] = []
    if starts.size == 0:
        return blocks
    for size in np.unique(sizes):
        rows = np.nonzero(sizes == size)[0]
        windows = np.lib.stride_tricks.sliding_window_view(buffer, int(size))
        matrix = windows[starts[rows]]  # (n, size) copy, one memcpy per row
        layout = joint_state_layout(matrix[0].tobytes())
        same = _rows_with_layout(matrix, layout)
        if np.all(same):
            blocks.append(_decode_matrix(matrix, layout, rows))
            continue
        blocks.append(_decode_matrix(matrix[same], layout, rows[same]))
        for row in np.nonzero(~same)[0]:  # rare: another frame_id or names of the same total size
            single = matrix[row : row + 1]
            blocks.append(
                _decode_matrix(single, joint_state_layout(single[0].tobytes()), rows[row : row + 1])
            )
    return blocks


@dataclass
class SkeletonsMessage:
    """One decoded Skeletons message: stamp and, per person, id, keypoint names, (K, 3) points, (K,) conf,
    and (messages with the per-keypoint bound, issue 24) the bounds (K,) [m] (empty: unknown) and the
    cameras used."""

    stamp_ns: int
    person_ids: list[int]
    names: list[tuple[str, ...]]
    keypoints: list[np.ndarray]
    confidence: list[np.ndarray]
    uncertainty: list[np.ndarray] = field(default_factory=list)
    cameras: list[tuple[str, ...]] = field(default_factory=list)


class SkeletonsDecoder:
    """Parse serialized ``ssm_interfaces/Skeletons``; the keypoint-name block of the previous person is
    remembered, so the 18 names are read as strings only when their bytes change. ``with_bounds``: the
    layout with ``position_uncertainty_m`` and ``cameras`` after ``confidence`` (False: older bags)."""

    def __init__(self, with_bounds: bool = True) -> None:
        self.with_bounds = bool(with_bounds)
        self._names_block = b""
        self._names: tuple[str, ...] = ()

    def _keypoint_names(self, cur: CdrCursor) -> tuple[str, ...]:
        cur.align(4)
        start = cur.pos
        block = self._names_block
        if block and cur.data[start : start + len(block)] == block:
            cur.pos = start + len(block)
            return self._names
        names = tuple(cur.strings())
        self._names_block = bytes(cur.data[start : cur.pos])
        self._names = names
        return names

    def __call__(self, data: bytes) -> SkeletonsMessage:
        """Decode one message; raises CdrError on any mismatch with the layout."""
        cur = CdrCursor(data)
        sec, nanosec = cur.stamp()
        cur.skip_string()  # frame_id
        count = cur.u32()
        out = SkeletonsMessage(sec * 1_000_000_000 + nanosec, [], [], [], [])
        for _ in range(count):
            cur.stamp()
            cur.skip_string()
            out.person_ids.append(cur.i32())
            out.names.append(self._keypoint_names(cur))
            n_points = cur.u32()
            out.keypoints.append(cur.f64_array(3 * n_points).reshape(n_points, 3))
            out.confidence.append(cur.f32_sequence())
            if self.with_bounds:
                out.uncertainty.append(cur.f32_sequence())
                out.cameras.append(tuple(cur.strings()))
        if cur.pos > cur.end:
            raise CdrError("Skeletons truncated")
        return out
