"""The executor's scaling preview (``ssm_interfaces/ScalingPreview``) as a ``candidate_window.PathPreview``
(pure: arrays in, no rclpy; issue 14, the live cell).

The simulated robot publishes on ``/panda/scaling_preview`` what ``RobotSim.scaling_preview`` gives the
in-process cell: the planned path-time rate (an ``AlphaTransition`` with its optional one-level
``previous``, times on the header's clock) and the nominal path q_n(s) ahead as samples (s, q, dq/ds,
d2q/ds2). The node turns each message into a ``PreviewSample`` (``preview_sample``) and each cycle takes
the newest one stamped before t0 (``input_buffer``), usable only when ``usable_preview`` says so; otherwise
``CycleInputs.path_preview`` is None and Approach 4 decides as Approach 1 (the safe behaviour).

``SampledPath`` interpolates the samples with one quintic Hermite polynomial per interval (q, q', q'' at both
ends, as ``ReferenceWindow`` does in time). The robot samples the task at its knots (``panda_sim_bridge.
preview``): every interval is then one rest-to-rest quintic segment of the task, which its Hermite quintic
reproduces exactly, so the path equals ``Task.evaluate`` to rounding (``test_path_preview_msg``: within
1e-10 rad, 1e-10 rad/s, 1e-9 rad/s^2 on both tasks). The schedule is rebuilt from the message's floats and
so is the sender's exactly (bit for bit).

Horizon. A candidate of ``speed_scaling`` reads the path up to the path time of t0 + t_r + T + D_b +
2 reference steps (``_CandidateCheck.option``: the window to when alpha_min is reached, D_b at most
``time_scaling.MAX_DURATION_S``, the longest transition ``retarget`` plans), with alpha <= 1 and the preview
at most ``PREVIEW_MAX_AGE_PERIODS`` periods older than t0: ``preview_horizon_s`` of path time from the
preview's own path time. The robot derives it from the supervisor's parameter file (one home).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ssm_supervisor.candidate_window import REFERENCE_STEP_S, PathPreview, hermite_coefficients
from ssm_supervisor.time_scaling import MAX_DURATION_S, AlphaTransition

# A preview may be this many supervisor periods older than t0: the robot publishes one when it changes (an
# override received: one per cycle) and at least once per period; two periods is the robot's own override
# watchdog (the executor stops without an override for that long).
PREVIEW_MAX_AGE_PERIODS = 2
PATH_END_TOLERANCE_S = 1e-9  # path times this far beyond the last sample are at it (rounding)


def preview_horizon_s(period_s: float, reaction_time_s: float) -> float:
    """Path time [s] the preview must cover from its own path time (module docstring): its age (at most
    ``PREVIEW_MAX_AGE_PERIODS`` periods), t_r + T to the next cycle's command, the longest transition to
    alpha_min and 2 reference steps."""
    return (
        PREVIEW_MAX_AGE_PERIODS * period_s
        + reaction_time_s
        + period_s
        + MAX_DURATION_S
        + 2 * REFERENCE_STEP_S
    )


class PreviewError(ValueError):
    """A preview message that cannot be used (malformed, NaN, inconsistent); the message is the reason."""


class SampledPath:
    """path(s) -> (q, dq/ds, d2q/ds2), each (m, n), from samples at path times ``s`` (m,), m >= 2, by one
    quintic Hermite polynomial per interval (module docstring). ``ends``: beyond the last sample the path
    rests at its last point (derivatives zero), as ``Task.evaluate`` after the task's end; otherwise a path
    time beyond the samples (or before the first) is a ``PreviewError``."""

    def __init__(self, s: np.ndarray, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray, ends: bool) -> None:
        self.s = np.asarray(s, dtype=float)
        self.q_last = np.asarray(q, dtype=float)[-1].copy()
        self.ends = bool(ends)
        T = np.diff(self.s).tolist()
        # (m - 1, 6, n): coefficients of (s - s_i)^k on each interval; then those of q' and q''
        self.c0 = hermite_coefficients(T, q[:-1], dq[:-1], ddq[:-1], q[1:], dq[1:], ddq[1:])
        self.c1 = self.c0[:, 1:] * np.arange(1.0, 6.0)[None, :, None]
        self.c2 = self.c1[:, 1:] * np.arange(1.0, 5.0)[None, :, None]

    @property
    def start_s(self) -> float:
        return float(self.s[0])

    @property
    def end_s(self) -> float:
        return float(self.s[-1])

    def __call__(self, s) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        s = np.atleast_1d(np.asarray(s, dtype=float))
        if not np.all(np.isfinite(s)):
            raise PreviewError("path time NaN or inf")
        lo, hi = float(s.min()), float(s.max())
        if lo < self.start_s - PATH_END_TOLERANCE_S:
            raise PreviewError(f"path time {lo:.6f} s before the preview's first sample {self.start_s:.6f} s")
        if hi > self.end_s + PATH_END_TOLERANCE_S and not self.ends:
            raise PreviewError(f"path time {hi:.6f} s beyond the preview's last sample {self.end_s:.6f} s")
        idx = np.clip(np.searchsorted(self.s, s, side="right") - 1, 0, self.c0.shape[0] - 1)
        tau = (np.minimum(s, self.end_s) - self.s[idx])[:, None]
        out = []
        for table in (self.c0, self.c1, self.c2):
            c = table[idx]  # (m, deg + 1, n)
            acc = c[:, -1].copy()
            for k in range(c.shape[1] - 2, -1, -1):
                acc *= tau
                acc += c[:, k]
            out.append(acc)
        after = s > self.end_s
        if after.any():  # ends: at rest at the last point
            out[0][after] = self.q_last
            out[1][after] = 0.0
            out[2][after] = 0.0
        return out[0], out[1], out[2]


def transition_from_fields(
    t_start_s, s_start_s, coeffs, duration_s, target, previous: AlphaTransition | None = None
) -> AlphaTransition:
    """An ``AlphaTransition`` from a message's fields; ``PreviewError`` if a value is NaN, inf or out of
    range (6 coefficients, duration >= 0, target in [0, 1])."""
    c = np.asarray(coeffs, dtype=float).reshape(-1)
    values = (float(t_start_s), float(s_start_s), float(duration_s), float(target))
    if c.shape != (6,):
        raise PreviewError(f"rate transition with {c.shape[0]} coefficients, expected 6")
    if not (all(math.isfinite(v) for v in values) and np.all(np.isfinite(c))):
        raise PreviewError("rate transition with NaN or inf")
    t_start, s_start, duration, target = values
    if duration < 0.0 or duration > MAX_DURATION_S * (1.0 + 1e-9):
        raise PreviewError(f"rate transition duration {duration!r} s outside [0, {MAX_DURATION_S}] s")
    if not 0.0 <= target <= 1.0:
        raise PreviewError(f"rate target {target!r} outside [0, 1]")
    return AlphaTransition(t_start, s_start, c.copy(), duration, target, previous)


def path_from_arrays(s, q, dq_ds, d2q_ds2, ends: bool, n_joints: int) -> SampledPath:
    """A ``SampledPath`` from flat message arrays (q and its derivatives row-major, len(s) x n_joints);
    ``PreviewError`` if the lengths do not match, a value is NaN or inf, or s is not increasing."""
    s = np.asarray(s, dtype=float).reshape(-1)
    m = s.shape[0]
    if m < 2:
        raise PreviewError(f"path with {m} sample(s), at least 2 needed")
    arrays = []
    for name, values in (("q", q), ("dq_ds", dq_ds), ("d2q_ds2", d2q_ds2)):
        a = np.asarray(values, dtype=float).reshape(-1)
        if a.shape[0] != n_joints * m:
            raise PreviewError(
                f"path {name} has {a.shape[0]} values for {m} samples, expected {n_joints * m}"
            )
        arrays.append(a.reshape(m, n_joints))
    if not (np.all(np.isfinite(s)) and all(np.all(np.isfinite(a)) for a in arrays)):
        raise PreviewError("path samples with NaN or inf")
    if not np.all(np.diff(s) > 0.0):
        raise PreviewError("path times not increasing")
    return SampledPath(s, *arrays, ends=ends)


@dataclass(frozen=True)
class PreviewSample:
    """A converted ``ScalingPreview`` message stamped ``stamp_s``: ``preview`` (None when the task is not
    running, ``running`` false, or on ``error``), ``status_stamp_s`` the newest supervisor status it
    includes."""

    stamp_s: float
    status_stamp_s: float = -math.inf
    running: bool = False
    preview: PathPreview | None = None
    error: str = ""


def preview_sample(
    stamp_s: float,
    running: bool,
    status_stamp_s: float,
    schedule: tuple,
    previous: tuple | None,
    s,
    q,
    dq_ds,
    d2q_ds2,
    path_ends: bool,
    n_joints: int,
) -> PreviewSample:
    """The ``PreviewSample`` of a message's fields: ``schedule`` and ``previous`` (None: no previous) as
    (t_start_s, s_start_s, coeffs, duration_s, target), for a robot of ``n_joints``. Never raises: a bad
    message is a sample with its ``error`` (then no preview)."""
    try:
        if not running:
            return PreviewSample(stamp_s, status_stamp_s, False)
        prev = None if previous is None else transition_from_fields(*previous)
        transition = transition_from_fields(*schedule, previous=prev)
        path = path_from_arrays(s, q, dq_ds, d2q_ds2, path_ends, n_joints)
        start = float(transition.path_time(stamp_s))
        if start < path.start_s - PATH_END_TOLERANCE_S:
            raise PreviewError(
                f"path samples start at {path.start_s:.6f} s, after the preview's {start:.6f} s"
            )
        return PreviewSample(stamp_s, status_stamp_s, True, PathPreview(transition, path))
    except (PreviewError, TypeError, ValueError) as exc:
        return PreviewSample(stamp_s, status_stamp_s, bool(running), error=f"scaling preview ignored: {exc}")


def usable_preview(
    sample: PreviewSample | None, t0_s: float, period_s: float, last_status_s: float | None
) -> tuple[PathPreview | None, str]:
    """(the preview for the cycle at t0, why there is none: "" when that is normal). None with a reason when
    it is missing, malformed (NaN included), older than ``PREVIEW_MAX_AGE_PERIODS`` periods, or does not
    include the override of the supervisor's last cycle (stamped ``last_status_s``; None: no cycle yet):
    the candidates would be predicted on a rate the executor no longer follows. None without a reason when
    the task is not running (no preview: Approach 1 and alpha_max, ``speed_scaling``)."""
    if sample is None:
        return None, "no scaling preview received: Approach 4 decides as Approach 1"
    if sample.error:
        return None, sample.error
    if not sample.running:
        return None, ""
    age = t0_s - sample.stamp_s
    if age > PREVIEW_MAX_AGE_PERIODS * period_s + 1e-6:
        return None, f"scaling preview {age * 1e3:.0f} ms old: Approach 4 decides as Approach 1"
    if last_status_s is not None and sample.status_stamp_s < last_status_s - 1e-6:
        return None, (
            f"scaling preview without the override of the last cycle (it includes the status of "
            f"{sample.status_stamp_s:.3f} s, not of {last_status_s:.3f} s): Approach 4 decides as Approach 1"
        )
    return sample.preview, ""
