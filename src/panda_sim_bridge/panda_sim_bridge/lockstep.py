"""What the ``sim`` node's 1 kHz loop decides about time (pure: numbers in, decisions out; no rclpy).

- **Pacing** (``tick_every``, ``wall_period_ns``, ``pace``): ticks are 1 ms of task time; in real time
  (``rate`` 1.0) or at a speed-up the loop sleeps to absolute deadlines ``mono0 + k x wall period`` and
  catches up back-to-back when it falls behind (a tick more than 1 ms late counts as a catch-up tick).
- **Sim-time lockstep** (``Lockstep``): the robot does not step to the tick at ``stamp_ns`` before the
  others followed it there (``Lockstep.behind``): the supervisor (the status of the cycle that began at or
  before ``stamp_ns - period``), with ``lockstep_skeletons`` the tracker (a frame stamped at or after
  ``stamp_ns - skeleton lag``) and each recorder of ``lockstep_recorders`` (recorded up to ``stamp_ns -
  recorder lag``). Skeletons and recorders count once they first reported. The wait is bounded
  (``LockstepWait``): whatever does not answer within the timeout is left out until it publishes again (a
  stopped node must not stall the cell); silent skeletons are left out first, alone, with a new timeout
  for the rest (the supervisor waits for the same frame and answers once it gives up on it).
- **Start** (``cell_is_up``, ``topics_not_recorded``): in a lockstep cell /clock is held at the origin
  until the supervisor's first status came, a skeleton publisher is up (with ``lockstep_skeletons``) and
  every recorder subscribes to every published topic.

Times: ``*_ns`` integer nanoseconds of sim (task) time or of the monotonic clock, ``*_s`` seconds of wall
(monotonic) time for the timeouts, as named.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field

DT_NS = 1_000_000  # one tick: 1 ms of task time (libfranka's 1 kHz)
POLL_S = 0.05  # longest single wait of the lockstep (wall): a finished loop notices within this
SUPERVISOR = "supervisor"
SKELETONS = "skeletons"
UNRECORDED_TOPICS = ("/rosout", "/parameter_events")  # the recorder's default exclusions


def tick_every(period_s: float) -> int:
    """Ticks (1 ms) between two publications of period ``period_s`` [s], at least 1."""
    return max(int(round(float(period_s) * 1000.0)), 1)


def ticks_per_sample(rate_hz: float) -> int:
    """Ticks (1 ms) between two samples published at ``rate_hz`` [Hz], at least 1."""
    return max(int(round(1000.0 / float(rate_hz))), 1)


def history_depth(rate_hz: float, history_s: float, minimum: int) -> int:
    """Keep-last depth of a reliable publisher at ``rate_hz`` that keeps ``history_s`` of samples for a
    subscriber that stalls (a keep-last writer overwrites what a reader has not acknowledged), >= minimum."""
    return max(int(math.ceil(float(rate_hz) * float(history_s))), int(minimum))


def uses_sim_time(rate: float, sim_time: bool) -> bool:
    """Whether the node publishes /clock: asked for, or any speed other than real time (1.0)."""
    return bool(sim_time) or float(rate) != 1.0


def wall_period_ns(rate: float) -> float:
    """Wall-clock time of one tick [ns] at speed ``rate`` (1.0 real time); 0.0 = no pacing (rate 0)."""
    return DT_NS / rate if rate > 0.0 else 0.0


def pace(deadline_ns: float, now_ns: int) -> tuple[float, bool]:
    """(sleep [ns], catch-up tick?) for a tick due at ``deadline_ns`` on the monotonic clock at ``now_ns``:
    sleep until the deadline if it is ahead; a tick more than 1 ms late is a catch-up tick (no sleep)."""
    delay = deadline_ns - now_ns
    if delay > 0:
        return delay, False
    return 0.0, delay < -DT_NS


@dataclass(frozen=True)
class LockstepConfig:
    """The lockstep's rules: ``period_ns`` the supervisor's period (0 = no lockstep), the lags of the
    skeletons and of the recorders [ns], the wall-clock timeout [s], whether skeletons are awaited and the
    recorders' node names."""

    period_ns: int = 0
    skeleton_lag_ns: int = 0
    recorder_lag_ns: int = 0
    timeout_s: float = 1.0
    skeletons: bool = False
    recorders: tuple[str, ...] = ()

    @classmethod
    def from_seconds(
        cls,
        sim_time: bool,
        period_s: float,
        skeleton_lag_s: float,
        recorder_lag_s: float,
        timeout_s: float,
        skeletons: bool,
        recorders: Iterable[str],
    ) -> LockstepConfig:
        """The rules from the node's parameters [s]; without sim time there is no lockstep at all."""
        return cls(
            period_ns=int(float(period_s) * 1e9) if sim_time else 0,
            skeleton_lag_ns=int(float(skeleton_lag_s) * 1e9),
            recorder_lag_ns=int(float(recorder_lag_s) * 1e9),
            timeout_s=float(timeout_s),
            skeletons=bool(sim_time and skeletons),
            recorders=tuple(str(n) for n in recorders if str(n)) if sim_time else (),
        )


@dataclass
class Lockstep:
    """What the robot knows of the others' progress (updated from the subscriptions) and the rules on it.

    ``latest_status_ns``: the newest status stamp (-1 none yet); ``latest_skeleton_ns``: the newest
    skeleton stamp (-1 none); ``recorded_ns``: per recorder the newest instant it reported recorded (-1
    none); the ``*_silent`` flags: left out after a timeout, until the input publishes again."""

    config: LockstepConfig = field(default_factory=LockstepConfig)
    latest_status_ns: int = -1
    latest_skeleton_ns: int = -1
    status_silent: bool = False
    skeletons_silent: bool = False
    recorded_ns: dict[str, int] = field(default_factory=dict)
    recorders_silent: set[str] = field(default_factory=set)

    def __post_init__(self) -> None:
        for name in self.config.recorders:
            self.recorded_ns.setdefault(name, -1)

    # ----- inputs ------------------------------------------------------------------------------------
    def on_status(self, stamp_ns: int) -> bool:
        """A status stamped ``stamp_ns``; False (ignored) if unstamped: it must not engage the lockstep."""
        if stamp_ns <= 0:
            return False
        self.latest_status_ns = max(self.latest_status_ns, stamp_ns)
        self.status_silent = False
        return True

    def on_skeletons(self, stamp_ns: int | None) -> bool:
        """A skeleton frame stamped ``stamp_ns`` (None: unset or unreadable, ignored)."""
        if stamp_ns is None:
            return False
        self.latest_skeleton_ns = max(self.latest_skeleton_ns, stamp_ns)
        self.skeletons_silent = False
        return True

    def on_progress(self, name: str, stamp_ns: int | None) -> bool:
        """Recorder ``name`` recorded up to ``stamp_ns`` (None: unset or unreadable, ignored)."""
        if stamp_ns is None:
            return False
        self.recorded_ns[name] = max(self.recorded_ns.get(name, -1), stamp_ns)
        self.recorders_silent.discard(name)
        return True

    # ----- rules -------------------------------------------------------------------------------------
    @property
    def engaged(self) -> bool:
        """The loop waits at each tick: a lockstep period is set and the supervisor's first status came."""
        return bool(self.config.period_ns) and self.latest_status_ns >= 0

    def behind(self, stamp_ns: int) -> list[str]:
        """What has not followed the robot to ``stamp_ns`` yet (empty: the robot may step there):
        ``supervisor``, ``skeletons`` and the names of the recorders behind (module docstring)."""
        c = self.config
        behind = []
        if self.latest_status_ns < stamp_ns - c.period_ns and not self.status_silent:
            behind.append(SUPERVISOR)
        if (
            c.skeletons
            and not self.skeletons_silent
            and 0 <= self.latest_skeleton_ns < stamp_ns - c.skeleton_lag_ns
        ):
            behind.append(SKELETONS)
        for name, recorded_ns in self.recorded_ns.items():
            if name not in self.recorders_silent and 0 <= recorded_ns < stamp_ns - c.recorder_lag_ns:
                behind.append(name)
        return behind

    def leave_out(self, names: Iterable[str]) -> None:
        """Stop waiting for ``names`` (``behind``'s names) until each publishes again."""
        for name in names:
            if name == SUPERVISOR:  # the executor's watchdog deals with it: do not crawl meanwhile
                self.status_silent = True
            elif name == SKELETONS:
                self.skeletons_silent = True
            else:
                self.recorders_silent.add(name)


@dataclass(frozen=True)
class WaitDecision:
    """One look of ``LockstepWait.poll``: ``wait_s`` how long to wait for news (wall) before looking again,
    None = step on; ``left_out`` what this look gave up on (for the log)."""

    wait_s: float | None
    left_out: tuple[str, ...] = ()


class LockstepWait:
    """The bounded wait of one tick at ``stamp_ns`` (module docstring), started at wall time ``now_s``."""

    def __init__(self, lockstep: Lockstep, stamp_ns: int, now_s: float, poll_s: float = POLL_S) -> None:
        self.lockstep = lockstep
        self.stamp_ns = stamp_ns
        self.poll_s = poll_s
        self.deadline_s = now_s + lockstep.config.timeout_s

    def poll(self, now_s: float) -> WaitDecision:
        """Step on, or wait at most ``wait_s`` more; what did not answer by the deadline is left out
        (skeletons first and alone, with a new timeout for the rest)."""
        behind = self.lockstep.behind(self.stamp_ns)
        if not behind:
            return WaitDecision(None)
        remaining = self.deadline_s - now_s
        if remaining > 0.0:
            return WaitDecision(min(remaining, self.poll_s))
        timeout_s = self.lockstep.config.timeout_s
        if SKELETONS in behind and len(behind) > 1:
            self.lockstep.leave_out([SKELETONS])
            self.deadline_s = now_s + timeout_s
            return WaitDecision(0.0, (SKELETONS,))  # look again at once, for the rest
        self.lockstep.leave_out(behind)
        return WaitDecision(None, tuple(behind))


def cell_is_up(
    latest_status_ns: int,
    origin_ns: int,
    skeletons_needed: bool,
    skeleton_publishers: int,
    not_recorded: list,
) -> bool:
    """Start of a lockstep run: the supervisor answered the clock held at the origin, a skeleton publisher
    is up (if the lockstep waits for skeletons) and no published topic lacks a recorder."""
    return (
        latest_status_ns >= origin_ns
        and (not skeletons_needed or skeleton_publishers > 0)
        and not not_recorded
    )


def topics_not_recorded(
    recorders: Iterable[str], subscribers: Mapping[str, Iterable[str]], progress_topic
) -> list[str]:
    """``"<recorder>: <topic>"`` for each published topic (``subscribers``: topic -> names of the nodes that
    subscribe to it, only topics with a publisher) a recorder does not subscribe to yet; the default
    exclusions and the recorders' own progress topics (``progress_topic(name)``) aside."""
    recorders = set(recorders)
    if not recorders:
        return []
    unrecorded = {*UNRECORDED_TOPICS, *(progress_topic(name) for name in recorders)}
    missing = []
    for topic, nodes in subscribers.items():
        if topic in unrecorded:
            continue
        missing += [f"{name}: {topic}" for name in sorted(recorders - set(nodes))]
    return missing
