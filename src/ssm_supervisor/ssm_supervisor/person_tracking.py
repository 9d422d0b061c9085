"""Per-person tracking between camera frames: no body part silently leaves the check (pure, no rclpy).

The paper checks each frame on its own: a body part the camera does not see in a frame (occluded, low
confidence, a tracking error) is in no capsule for that cycle, and a hidden trunk makes the skeleton unknown
(a fault stop: 8-15 % of the frames of the camera pipeline). Here each person is a track that keeps every
part where it was last seen:

- **Association.** A person of the new frame continues the track whose parts are nearest: the median
  distance d between the midpoints of the parts seen in both (robust to a few parts that jump) must satisfy
  d <= median(v_p (t - t_p)) + noise, v_p the
  part's speed bound (``zones.v_h_m_s``, arms and hands ``zones.v_h_arm_m_s``), t_p when it was last seen,
  noise ``tracking.association_noise_m``. Person ids of the message are not used (an id that jumps changes
  nothing); a person beyond every gate is a new track, so a skeleton that teleports is a new person, and its
  old place is held as below.
- **Held parts.** A part not seen in the frame keeps its last segment and the stamp it was seen at
  (``HumanCapsules.seen_s``); the check grows its radius by v_p (t0 - t_p) (``zones.human_allowance_m``), the
  farthest it can have moved since. A part seen again farther than v_p (t - t_p) + noise from where it was
  (a part that jumps, left and right swapped) is taken, and its old place is kept as a *ghost* capsule
  until ``tracking.hold_time_s`` has passed, so no clear rests on a move the physics cannot make.
- **Reach envelopes.** A part is also bounded by a sphere around a point it hangs from: the neck, radius
  ``CapsuleParams.reach_m`` (half the shoulder width and the arm segments of the tallest body), or, for
  forearms and hands, its elbow, radius ``CapsuleParams.elbow_reach_m``; plus the part's capsule radius,
  and grown like the anchor by the part's speed times the anchor's age. The neck is the top of the trunk or
  the bottom of the head; from any other seen part it is known to within ``CapsuleParams.neck_offset_m``
  (half the shoulder width from a shoulder, plus the upper arm from an elbow, ...), which is added to the
  radius. Of the held capsule and the envelopes, the smallest (radius plus growth) is checked; beyond the
  hold time or never seen, only the envelopes.
- **Faults.** A person with no part seen within the hold time cannot be bounded; such a track is dropped
  (the person has left the view). A person whose trunk has never been seen and who has no part to anchor
  it is unknown: a fault.
- **Frames out of order** (stamped before the last one used) are ignored, with a note.

Keypoint bounds (``BodyParts.inflation_m``): a held part keeps the bound it was seen with, and a reach
envelope grows by its anchor's bound.

``tracking.hold_time_s`` = 0.5 s: the authors' code held a missing keypoint for 0.5 s (issue 13).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ssm_supervisor.capsules import (
    HUMAN_CAPSULE_NAMES,
    BodyParts,
    CapsuleParams,
    HumanCapsules,
)

TRUNK = HUMAN_CAPSULE_NAMES.index("trunk")


@dataclass(frozen=True)
class TrackingParams:
    """Parameters ``tracking.*``."""

    enabled: bool  # False: every frame on its own (the paper)
    hold_time_s: float  # a part unseen this long is no longer held (authors' code: 0.5 s)
    association_noise_m: float  # keypoint noise allowed in association and jump tests


@dataclass(frozen=True)
class Track:
    """One person: every part's last segment (P, 2, 3) and when it was seen (P,) (-inf: never)."""

    track_id: int
    person_id: int  # id in the latest message (for display)
    segments_m: np.ndarray
    seen_s: np.ndarray
    inflation_m: np.ndarray | None = None  # (P,) each part's keypoint bound when last seen (None: 0)


@dataclass(frozen=True)
class Ghost:
    """The old place of a part that jumped: held until the hold time has passed."""

    part: int
    person_id: int
    segment_m: np.ndarray  # (2, 3)
    seen_s: float
    inflation_m: float = 0.0  # its keypoint bound when last seen


@dataclass(frozen=True)
class PeopleTracks:
    """The tracker's state between cycles."""

    tracks: tuple[Track, ...] = ()
    ghosts: tuple[Ghost, ...] = ()
    frame_stamp_s: float = -np.inf
    next_id: int = 0


@dataclass(frozen=True)
class TrackedHumans:
    """What one update gives: the new state, the capsules to check, faults and notes."""

    tracks: PeopleTracks
    humans: HumanCapsules
    faults: tuple[str, ...]
    notes: tuple[str, ...]


def update_tracks(
    prev: PeopleTracks,
    parts: BodyParts,
    stamp_s: float,
    t0_s: float,
    capsules: CapsuleParams,
    tracking: TrackingParams,
    part_speed_m_s: np.ndarray,
) -> TrackedHumans:
    """Take the frame ``parts`` stamped ``stamp_s`` (if newer than the last) and give the capsules at t0.

    ``part_speed_m_s`` (P,): the speed bound of each part (module docstring).
    """
    notes: list[str] = []
    faults: list[str] = []
    state = prev
    if stamp_s > prev.frame_stamp_s:
        state = _associate(prev, parts, float(stamp_s), tracking, part_speed_m_s, notes)
        faults += [
            f"unknown skeleton: person {parts.person_ids[i]}: no capsule valid (nothing to track)"
            for i in np.flatnonzero(~parts.valid.any(axis=1))
        ]
    elif stamp_s < prev.frame_stamp_s:
        notes.append(
            f"skeleton frame stamped {stamp_s:.3f} s, before the last one used ({prev.frame_stamp_s:.3f} s): "
            "ignored (out of order)"
        )
    state = _expire(state, float(t0_s), tracking.hold_time_s, notes)
    humans, emitted = _emit(state, parts, float(t0_s), capsules, tracking, part_speed_m_s, notes)
    return TrackedHumans(state, humans, tuple(faults + emitted), tuple(notes))


# ----- association ----------------------------------------------------------------------------------------
def _associate(prev, parts: BodyParts, stamp: float, tracking, speed, notes) -> PeopleTracks:
    """Tracks after the frame: each observed person continues its nearest gated track, or starts one."""
    tracks = list(prev.tracks)
    ghosts = list(prev.ghosts)
    next_id = prev.next_id
    pairs = _gated_pairs(tracks, parts, stamp, tracking.association_noise_m, speed)
    taken_t: set[int] = set()
    taken_o: set[int] = set()
    for _, i, j in pairs:
        if i in taken_o or j in taken_t:
            continue
        taken_o.add(i)
        taken_t.add(j)
        tracks[j] = _continue(tracks[j], parts, i, stamp, tracking, speed, ghosts, notes)
    for i in range(parts.valid.shape[0]):
        if i in taken_o or not parts.valid[i].any():
            continue
        seen = np.where(parts.valid[i], stamp, -np.inf)
        segs = np.where(parts.valid[i][:, None, None], parts.segments_m[i], np.nan)
        infl = None if parts.inflation_m is None else np.where(parts.valid[i], parts.inflation_m[i], 0.0)
        tracks.append(Track(next_id, int(parts.person_ids[i]), segs, seen, infl))
        next_id += 1
    return PeopleTracks(tuple(tracks), tuple(ghosts), stamp, next_id)


def _gated_pairs(tracks, parts: BodyParts, stamp: float, noise_m: float, speed) -> list:
    """(cost, observed index, track index) of every pair within its gate, cheapest first."""
    pairs = []
    for i in range(parts.valid.shape[0]):
        mid_o = parts.segments_m[i].mean(axis=1)  # (P, 3)
        for j, tr in enumerate(tracks):
            common = parts.valid[i] & np.isfinite(tr.seen_s)
            if not common.any():
                continue
            d = np.median(np.linalg.norm(mid_o[common] - tr.segments_m[common].mean(axis=1), axis=1))
            gate = float(np.median(speed[common] * (stamp - tr.seen_s[common]))) + noise_m
            if d <= gate:
                pairs.append((float(d), i, j))
    return sorted(pairs)


def _continue(tr: Track, parts: BodyParts, i: int, stamp, tracking, speed, ghosts: list, notes) -> Track:
    """Track ``tr`` updated with observed person ``i``; parts that jumped leave a ghost at their old place."""
    segs, seen = tr.segments_m.copy(), tr.seen_s.copy()
    infl = _inflation(tr)
    for p in np.flatnonzero(parts.valid[i]):
        new = parts.segments_m[i, p]
        if np.isfinite(seen[p]):
            moved = float(np.linalg.norm(new - segs[p], axis=1).max())
            allowed = speed[p] * (stamp - seen[p]) + tracking.association_noise_m
            if moved > allowed:
                ghosts.append(Ghost(int(p), tr.person_id, segs[p].copy(), float(seen[p]), float(infl[p])))
                notes.append(
                    f"person {tr.person_id}: {HUMAN_CAPSULE_NAMES[p]} jumped {moved:.2f} m in "
                    f"{(stamp - seen[p]) * 1e3:.0f} ms (at most {allowed:.2f} m): its old place is held"
                )
        segs[p], seen[p] = new, stamp
        if parts.inflation_m is not None:
            infl[p] = parts.inflation_m[i, p]
    return Track(tr.track_id, int(parts.person_ids[i]), segs, seen, infl)


def _inflation(tr: Track) -> np.ndarray:
    """The track's per-part keypoint bounds (P,) [m] (a copy; zeros when it has none)."""
    return np.zeros(tr.seen_s.shape[0]) if tr.inflation_m is None else tr.inflation_m.copy()


def _expire(state: PeopleTracks, t0: float, hold_s: float, notes) -> PeopleTracks:
    """Drop ghosts older than the hold time and tracks with no part seen within it."""
    ghosts = tuple(g for g in state.ghosts if t0 - g.seen_s <= hold_s)
    tracks = []
    for tr in state.tracks:
        if t0 - tr.seen_s.max() <= hold_s:
            tracks.append(tr)
        else:
            notes.append(f"person {tr.person_id} unseen for more than {hold_s:.2f} s: no longer tracked")
    return PeopleTracks(tuple(tracks), ghosts, state.frame_stamp_s, state.next_id)


# ----- the capsules to check ------------------------------------------------------------------------------
HEAD = HUMAN_CAPSULE_NAMES.index("head")
# Points near the neck: (part, end, uses neck_offset_m of the part): the top of the trunk and the bottom of
# the head are the neck; the upper end of an arm part is a shoulder, an elbow or a wrist.
NECK_ANCHORS = ((TRUNK, 0, False), (HEAD, 1, False)) + tuple((p, 0, True) for p in range(2, 8))
ELBOW_ANCHORS = {4: ((2, 1), (4, 0)), 5: ((3, 1), (5, 0)), 6: ((2, 1), (4, 0)), 7: ((3, 1), (5, 0))}
"""Forearm or hand -> its elbow: the lower end of the upper arm, the upper end of the forearm."""


def _emit(state: PeopleTracks, parts: BodyParts, t0, capsules: CapsuleParams, tracking, speed, notes):
    """HumanCapsules (with seen_s) of every track and ghost at t0, and the faults."""
    lengths = _Lengths.of(capsules)
    radii = lengths.radii
    hold = tracking.hold_time_s
    segs, rad, names, ids, seen, faults, unknown = [], [], [], [], [], [], []
    bounded = 0
    for tr in state.tracks:
        age = t0 - tr.seen_s
        unbounded = []
        for p in range(tr.seen_s.shape[0]):
            options = _bounds(tr, p, age, lengths, hold)
            if not options:
                unbounded.append(HUMAN_CAPSULE_NAMES[p])
                continue
            r, stamp, part, end = min(options, key=lambda o: o[0] + speed[p] * (t0 - o[1]))
            bounded += int(stamp < state.frame_stamp_s or end is not None)
            segs.append(tr.segments_m[p] if end is None else tr.segments_m[part, end][None].repeat(2, axis=0))
            rad.append(r)
            seen.append(stamp)
            names.append(HUMAN_CAPSULE_NAMES[p])
            ids.append(tr.person_id)
        if unbounded:
            reason = f"person {tr.person_id}: {', '.join(unbounded)} not seen and no part seen to bound them"
            faults.append(f"unknown skeleton: {reason}")
            unknown.append((tr.person_id, reason))
    for g in state.ghosts:
        segs.append(g.segment_m)
        rad.append(radii[g.part] + g.inflation_m)
        names.append(HUMAN_CAPSULE_NAMES[g.part])
        ids.append(g.person_id)
        seen.append(g.seen_s)
    if bounded or state.ghosts:
        notes.append(
            f"tracking: {bounded} part(s) held or bounded by reach, {len(state.ghosts)} old place(s) held"
        )
    humans = HumanCapsules(
        segments_m=np.asarray(segs, dtype=float).reshape(-1, 2, 3),
        radii_m=np.asarray(rad, dtype=float),
        names=tuple(names),
        person_ids=np.asarray(ids, dtype=np.int64),
        dropped=parts.dropped,
        unknown=tuple(unknown),
        people=len(state.tracks) - len(unknown),
        seen_s=np.asarray(seen, dtype=float),
    )
    return humans, faults


@dataclass(frozen=True)
class _Lengths:
    """The capsule lengths the bounds use, from ``CapsuleParams`` once per update (8,) each [m]."""

    radii: np.ndarray
    reach: np.ndarray
    neck_offset: np.ndarray
    elbow_reach: np.ndarray

    @classmethod
    def of(cls, capsules: CapsuleParams) -> _Lengths:
        return cls(capsules.radii_m(), capsules.reach_m(), capsules.neck_offset_m(), capsules.elbow_reach_m())


def _bounds(tr: Track, p: int, age: np.ndarray, lengths: _Lengths, hold: float) -> list:
    """(radius, seen stamp, part, end) of every bound of part ``p``: the part as last seen (within the hold
    time; part ``p``, end None: its segment) and the reach envelopes around its fresh anchors (the point
    ``segments_m[part, end]`` as a zero-length segment; module docstring). Only the bound ``_emit`` keeps is
    built into a segment."""
    r_p = lengths.radii[p]
    infl = _inflation(tr)  # keypoint bounds: a part's own for its segment, an anchor's for its envelope
    out = []
    if age[p] <= hold:
        out.append((r_p + infl[p], float(tr.seen_s[p]), p, None))
    anchors = [
        (part, end, lengths.reach[p] + infl[part] + (lengths.neck_offset[part] if shifted else 0.0))
        for part, end, shifted in NECK_ANCHORS
        if part != p and part < age.shape[0]
    ]
    anchors += [
        (part, end, lengths.elbow_reach[p] + infl[part])
        for part, end in ELBOW_ANCHORS.get(p, ())
        if part != p
    ]
    for part, end, reach in anchors:
        if age[part] <= hold:
            out.append((reach + r_p, float(tr.seen_s[part]), part, end))
    return out
