"""The supervisor's inputs between two cycles and what each cycle takes of them (pure: no rclpy).

The node converts every message it receives (or, for the polled 1 kHz joint states, only the one a cycle
uses) into a sample and hands it to an ``InputBuffer``:

- ``add``: a sample stamped ``stamp_s`` waits in its input's queue (at most ``MAX_PENDING``: a cycle that
  does not come, a stopped clock, must not pile them up);
- ``select``: at cycle start t0 the newest sample stamped before t0 of each input is taken, one stamped in
  [t0, t0 + period] is held for the next cycle (``usable_sample``: in sim time the samples of instant t0
  come with the /clock that starts the cycle, so whether they are in yet is a race; leaving them to the
  next cycle makes every decision of a sim-time cell reproducible);
- ``install``: the taken sample becomes the input's newest usable one (it stays until a newer one comes,
  and ages into a fault in the cycle if none does);
- ``cycle_inputs``: the ``cycle_data.CycleInputs`` of t0 from the installed samples, conversion errors
  included (a malformed joint state or skeleton message is the core's fault, with its reason); with
  ``preview`` (Approach 4) the installed scaling preview as ``path_preview`` when
  ``path_preview_msg.usable_preview`` accepts it (else None: Approach 4 decides as Approach 1), and why not
  in ``preview_problem``.

``SkeletonLockstep`` is the sim-time lockstep rule of the skeleton wait: given the newest skeleton stamp,
t0, the lag and the time waited, wait for the frame the simulated robot waited for, take what is there, or
give up (the skeletons are then silent until the next frame comes).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field

import numpy as np

from ssm_supervisor.cycle_data import CycleInputs, no_people
from ssm_supervisor.path_preview_msg import PreviewSample, usable_preview
from ssm_supervisor.reference import ReferenceWindow

SAME_INSTANT_S = 1e-6  # stamps this close to t0 are of t0 (float seconds: 1200000000 ns * 1e-9 > 1.2)
MAX_PENDING = 8  # samples kept per input between two cycles
JOINT_STATES, REFERENCE, SKELETONS, PREVIEW = "joint_states", "reference", "skeletons", "scaling_preview"
INPUTS = (JOINT_STATES, REFERENCE, SKELETONS, PREVIEW)


def usable_sample(samples: list, t0_s: float, period_s: float) -> tuple[object | None, object | None]:
    """Of ``samples`` [(stamp_s, sample), ...]: (the sample to use, the sample to hold for the next cycle),
    each a (stamp_s, sample) pair or None. Used: the newest stamped before t0; held: the newest stamped in
    [t0, t0 + period]. With nothing before t0 the held one is used at once (a sim-time robot running ahead
    of the supervisor without lockstep). Samples stamped more than a period after t0 are usable: the cycle
    reports their clock mismatch."""
    use = held = None
    for pair in samples:
        t = pair[0]
        if t0_s - SAME_INSTANT_S <= t <= t0_s + period_s:
            if held is None or t >= held[0]:
                held = pair
        elif use is None or t >= use[0]:
            use = pair
    if use is None:
        return held, None
    return use, held


@dataclass(frozen=True)
class JointStateSample:
    """A converted joint state: (q, dq) in the robot description's joint order, or ``error`` (then q, dq are None)."""

    stamp_s: float
    q_rad: np.ndarray | None = None
    dq_rad_s: np.ndarray | None = None
    error: str = ""


@dataclass(frozen=True)
class SkeletonSample:
    """A converted Skeletons message (people may be 0), or ``error`` (then nobody)."""

    stamp_s: float
    keypoints_m: np.ndarray = field(default_factory=lambda: no_people()[0])
    confidence: np.ndarray = field(default_factory=lambda: no_people()[1])
    person_ids: np.ndarray = field(default_factory=lambda: no_people()[2])
    error: str = ""
    position_uncertainty_m: np.ndarray | None = None  # (n, 18) [m] per-keypoint bounds (None: none given)


@dataclass(frozen=True)
class ReferenceSample:
    """A converted reference window, or ``error`` (then none: the prediction uses the joint state)."""

    window: ReferenceWindow | None
    error: str = ""


class InputBuffer:
    """The queued and the installed (newest usable) sample of each input (module docstring)."""

    def __init__(self, period_s: float, max_pending: int = MAX_PENDING) -> None:
        self.period_s = period_s
        self.max_pending = max_pending
        self.pending: dict[str, list] = {name: [] for name in INPUTS}
        self.joint_state: JointStateSample | None = None
        self.skeletons: SkeletonSample | None = None
        self.reference: ReferenceSample | None = None
        self.preview: PreviewSample | None = None
        self.preview_problem = ""  # why the last cycle_inputs(preview=True) had no path_preview ("": normal)

    def add(self, name: str, stamp_s: float, sample: object) -> None:
        """Queue ``sample`` of input ``name`` (stamped ``stamp_s``) for the next cycles."""
        pending = self.pending[name]
        pending.append((stamp_s, sample))
        del pending[: -self.max_pending]

    def extend(self, name: str, pairs: Iterable[tuple[float, object]]) -> None:
        """Queue the samples a cycle took itself (the polled joint states: at most what one take gives, so
        not bounded again here)."""
        self.pending[name].extend(pairs)

    def select(self, t0_s: float) -> dict[str, object]:
        """{input: its sample to use at t0} for the inputs that have one (``usable_sample``); a sample of
        t0 or later is held for the next cycle, the older ones are dropped."""
        taken = {}
        for name, samples in self.pending.items():
            use, held = usable_sample(samples, t0_s, self.period_s)
            self.pending[name] = [held] if held is not None else []
            if use is not None:
                taken[name] = use[1]
        return taken

    def install(self, sample: JointStateSample | SkeletonSample | ReferenceSample | PreviewSample) -> None:
        """``sample`` becomes the newest usable one of its input."""
        if isinstance(sample, PreviewSample):
            self.preview = sample
        elif isinstance(sample, JointStateSample):
            self.joint_state = sample
        elif isinstance(sample, SkeletonSample):
            self.skeletons = sample
        elif isinstance(sample, ReferenceSample):
            self.reference = sample
        else:
            raise TypeError(f"not an input sample: {type(sample).__name__}")

    @property
    def skeleton_stamp_s(self) -> float | None:
        """Stamp of the installed skeletons (None: none yet)."""
        return None if self.skeletons is None else self.skeletons.stamp_s

    @property
    def joint_state_error(self) -> str:
        return "" if self.joint_state is None else self.joint_state.error

    def has_skeletons(self) -> bool:
        """Whether any skeleton frame came (installed or queued)."""
        return self.skeletons is not None or bool(self.pending[SKELETONS])

    def newest_skeleton_stamp_s(self) -> float:
        """The newest skeleton stamp, queued or installed (-inf: none)."""
        stamps = [t for t, _ in self.pending[SKELETONS]]
        if self.skeletons is not None:
            stamps.append(self.skeletons.stamp_s)
        return max(stamps, default=-math.inf)

    def newest_preview_status_s(self) -> float:
        """The newest supervisor status stamp a scaling preview includes, queued or installed (-inf: none)."""
        stamps = [s.status_stamp_s for _, s in self.pending[PREVIEW]]
        if self.preview is not None:
            stamps.append(self.preview.status_stamp_s)
        return max(stamps, default=-math.inf)

    def cycle_inputs(
        self, t0_s: float, preview: bool = False, last_status_s: float | None = None
    ) -> CycleInputs:
        """The cycle's inputs at t0 from the installed samples (NaN joints and no stamp when there is no
        usable joint state; the conversion errors go to the core, which words the fault). ``preview``
        (Approach 4): ``path_preview`` from the installed scaling preview if ``usable_preview`` accepts it at
        t0 with the supervisor's last status stamped ``last_status_s``."""
        path_preview, self.preview_problem = (
            usable_preview(self.preview, t0_s, self.period_s, last_status_s) if preview else (None, "")
        )
        js, sk, ref = self.joint_state, self.skeletons, self.reference
        nan7 = np.full(7, np.nan)
        usable_js = js is not None and not js.error
        kp, conf, ids = no_people() if sk is None else (sk.keypoints_m, sk.confidence, sk.person_ids)
        return CycleInputs(
            t0_s=t0_s,
            q_rad=js.q_rad if usable_js else nan7,
            dq_rad_s=js.dq_rad_s if usable_js else nan7,
            joint_state_stamp_s=js.stamp_s if usable_js else None,
            keypoints_m=kp,
            confidence=conf,
            person_ids=ids,
            skeleton_stamp_s=None if sk is None else sk.stamp_s,
            reference=None if ref is None else ref.window,
            skeleton_error="" if sk is None else sk.error,
            joint_state_error="" if js is None else js.error,
            path_preview=path_preview,
            path_preview_missing=bool(preview and path_preview is None and self.preview_problem),
            position_uncertainty_m=None if sk is None else sk.position_uncertainty_m,
        )


@dataclass(frozen=True)
class LockstepParams:
    """The supervisor's sim-time lockstep parameters (node parameters, not supervisor parameters: a
    real-time supervisor never waits for an input; the cell passes the simulated robot's values)."""

    skeleton_lag_s: float = field(
        default=0.0,
        metadata={
            "name": "lockstep_skeleton_lag_s",
            "help": "sim time: wait for a skeleton stamped at or after t0 - this [s]; 0 = off",
            "source": "off; the cell gives the sim's lockstep_skeleton_lag_s (cell.yaml)",
        },
    )
    timeout_s: float = field(
        default=1.0,
        metadata={
            "name": "lockstep_timeout_s",
            "help": "sim time: longest wall-clock wait for that skeleton [s]",
            "source": "the sim's lockstep_timeout_s; the cell gives half of it (ssm_bringup cell.py)",
        },
    )

    def __post_init__(self) -> None:
        from ssm_supervisor.params import ParameterError

        for f in self.__dataclass_fields__.values():
            value = getattr(self, f.name)
            if (
                isinstance(value, bool)
                or not isinstance(value, (int, float))
                or not (math.isfinite(value) and value >= 0)
            ):
                raise ParameterError(f"{f.metadata['name']} must be a number >= 0 [s] (got {value!r})")


TAKE, WAIT, GIVE_UP = "take", "wait", "give up"


def preview_wait(
    last_status_s: float | None,
    newest_status_s: float,
    have_previews: bool,
    waited_s: float,
    timeout_s: float,
) -> str:
    """Sim time, lockstep, Approach 4: before its cycle the supervisor waits (wall clock, at most
    ``timeout_s``) for a scaling preview that includes its last status (stamped ``last_status_s``). The
    simulated robot published it at the tick it applied that status, before it stepped on (the lockstep), so
    it is on its way; the cycle's decisions then do not depend on how fast it travels. ``TAKE`` the inputs as
    they are (no status yet, no preview ever, or it came), ``WAIT`` or ``GIVE_UP``."""
    if last_status_s is None or not have_previews or newest_status_s >= last_status_s - SAME_INSTANT_S:
        return TAKE
    return GIVE_UP if waited_s > timeout_s else WAIT


@dataclass
class SkeletonLockstep:
    """Sim time, lockstep: before its cycle at t0 the supervisor waits (wall clock, at most ``timeout_s``)
    for a skeleton frame stamped at or after t0 - ``skeleton_lag_s``. The simulated robot did not step to
    t0 before it had such a frame (panda_sim_bridge ``lockstep_skeletons``, same lag), so the frame is on
    its way: the tracker sent it to both at once, over separate connections, and the robot's /clock can
    overtake it. Only once skeletons came; a frame that does not come makes the skeletons ``silent`` (no
    more waits until the next frame: the skeleton then ages into a fault)."""

    params: LockstepParams
    silent: bool = False

    def on_frame(self) -> None:
        """A skeleton frame came: wait for the skeletons again."""
        self.silent = False

    def wanted_s(self, t0_s: float) -> float:
        """The oldest stamp the cycle at t0 waits for."""
        return t0_s - self.params.skeleton_lag_s - SAME_INSTANT_S

    def decide(self, t0_s: float, newest_stamp_s: float, have_skeletons: bool, waited_s: float) -> str:
        """``TAKE`` the inputs as they are, ``WAIT`` (poll again) or ``GIVE_UP`` (then ``silent``)."""
        if self.params.skeleton_lag_s <= 0.0 or self.silent or not have_skeletons:
            return TAKE
        if newest_stamp_s >= self.wanted_s(t0_s):
            return TAKE
        if waited_s > self.params.timeout_s:
            self.silent = True
            return GIVE_UP
        return WAIT
