"""Offline stepping of the simulated robot: executor + libfranka-like command check + arm, 1 ms per step.

``RobotSim`` is what the node runs and what the batch study and the tests use in-process without ROS:

    sim = RobotSim("test_A", mode="kinematic")
    sim.push_status(clear_to_resume=True, stamp_s=0.0)
    while not sim.done:
        sim.step()                        # or sim.advance(50) between two supervisor cycles
        ...sim.joint_state(), sim.reference_window(), sim.status()
        sim.push_stop(stop_trajectory, start_time_s=t0 + t_r)

Speed: commands are produced in blocks (up to ``BLOCK_TICKS`` ticks, never across an event: stop start,
segment end, watchdog deadline) with vectorised polynomial evaluation, and checked per block; an input
(``push_stop``, ``push_status``) discards the rest of the current block so the next tick is planned anew.
Each ``step`` then costs an index increment (kinematic) or one controller + forward-dynamics update (dynamic).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from panda_sim_bridge.arm import ArmConfig, DynamicArm, KinematicArm
from panda_sim_bridge.command_check import CommandMonitor, Violation
from panda_sim_bridge.executor import Block, Executor, ExecutorConfig, ReferenceWindow
from panda_sim_bridge.segments import ERROR, MODES, STOPPED
from panda_sim_bridge.stops import StopRequest
from panda_sim_bridge.tasks import Task, load_task
from ssm_supervisor.robot_description import DEFAULT_ROBOT, load_description
from ssm_supervisor.robot_model import JointLimits, load_limits

BLOCK_TICKS = 50  # one supervisor period at 1 kHz


@dataclass(frozen=True)
class JointState:
    """Measured joint state: position [rad], velocity [rad/s], effort [Nm], each (n,), at ``time_s``."""

    time_s: float
    position: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray


@dataclass(frozen=True)
class SimStatus:
    """The task status (fields of ssm_interfaces/TaskStatus, plus a few statistics)."""

    time_s: float
    task_name: str
    state: int  # ssm_interfaces/TaskStatus.STATE_* (index in segments.MODES)
    state_name: str
    progress: float
    nominal_time_s: float
    elapsed_s: float
    stops: int
    watchdog_stops: int
    late_stops: int
    ignored_stops: int
    tracking_error_rad: float  # max |q_cmd - q_meas| over joints, last period
    max_tracking_error_rad: float  # the same, max since start
    done: bool
    error: str
    speed_override: float = 1.0  # alpha commanded at the last tick (issue 14; 1 = nominal rate)
    override_note: str = ""  # why the latest override was clamped (NaN -> 0, outside [0, 1]); "" if valid


@dataclass(frozen=True)
class Trace:
    """What ``advance(..., record=True)`` returns: per tick the time [s], mode index (``segments.MODES``),
    nominal time [s], commanded and measured states (n, n_q)."""

    time_s: np.ndarray
    mode: np.ndarray
    nominal_time_s: np.ndarray  # s of the executor at each tick
    q_cmd: np.ndarray
    dq_cmd: np.ndarray
    ddq_cmd: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    tau: np.ndarray


class RobotSim:
    """The simulated Panda with its task executor, stepped 1 ms at a time (module docstring).

    ``model``: an ``ssm_supervisor.robot_model.RobotModel`` (optional in kinematic mode: with it, efforts
    and the resume's torque check are computed; created if None in dynamic mode). ``start_s``: the nominal
    time the task starts from (``Executor``); a running start (``wait_for_clear_to_start`` false) mid-task
    puts the kinematic arm and the command history on the task's motion at that instant.
    """

    def __init__(
        self,
        task: Task | str = "test_A",
        mode: str | None = None,
        *,
        executor_config: ExecutorConfig | None = None,
        arm_config: ArmConfig | None = None,
        model=None,
        limits: JointLimits | None = None,
        start_s: float = 0.0,
        robot: str = DEFAULT_ROBOT,
    ):
        robot = model.description if model is not None else robot  # the model's robot, else ``robot``
        self.task = load_task(task, robot=robot) if isinstance(task, str) else task
        arm_config = arm_config or ArmConfig()
        if mode is not None:
            arm_config = ArmConfig(**{**arm_config.__dict__, "mode": mode})
        if arm_config.mode not in ("kinematic", "dynamic"):
            raise ValueError(f"mode must be 'kinematic' or 'dynamic', got {arm_config.mode!r}")
        self.arm_config = arm_config
        self.limits = limits or (model.limits if model is not None else load_limits(robot))
        self.robot = robot
        self.joint_names = load_description(robot).joint_names  # the order of every joint vector
        self.executor = Executor(self.task, self.limits, executor_config, model, start_s=start_s)
        self.dt_s = self.executor.dt_s
        q0, dq0, ddq0 = self.executor.commanded_state()
        running = self.executor.mode != STOPPED
        if running and arm_config.mode != "kinematic":
            raise ValueError("a running start (wait_for_clear_to_start false) needs the kinematic arm")
        self.monitor = CommandMonitor(self.limits, self.dt_s, q0)
        if running:  # the commands of the two ticks before t = 0, then t = 0 (backward differences)
            self.monitor.accept(self.task.evaluate(start_s + self.dt_s * np.array([-2.0, -1.0, 0.0]), 0)[0])
        if arm_config.mode == "dynamic":
            plant, controller = _dynamic_models(model, arm_config)
            self.arm = DynamicArm(q0, plant, controller, arm_config, self.dt_s)
        else:
            self.arm = KinematicArm(q0, model)
            if running:
                self.arm.track(q0, dq0, ddq0)
        self._kinematic = arm_config.mode == "kinematic"
        self.violation: Violation | None = None
        self.max_tracking_error_rad = 0.0
        self._inject: tuple | None = None
        self._block: Block | None = None
        self._bq = self._bdq = self._bddq = None
        self._i = self._n = 0
        self._bad = -1
        self._pending_violation: Violation | None = None
        self._cmd = (q0, dq0, ddq0)

    # ----- time and state -----------------------------------------------------------------------------
    @property
    def tick(self) -> int:
        """Number of 1 ms periods simulated so far."""
        return self.executor.tick

    @property
    def time_s(self) -> float:
        """Task time of the last step [s]."""
        return self.executor.time_s

    @property
    def mode(self) -> str:
        return self.executor.mode

    @property
    def done(self) -> bool:
        return self.executor.done

    @property
    def in_error(self) -> bool:
        return self.executor.mode == ERROR

    def joint_state(self) -> JointState:
        """Measured state after the last step (copies)."""
        arm = self.arm
        return JointState(self.time_s, np.array(arm.q), np.array(arm.dq), np.array(arm.effort()))

    def command(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, dq, ddq) commanded at the last step (copies)."""
        if self._block is not None and self._i > 0:
            i = self._i - 1
            return self._bq[i].copy(), self._bdq[i].copy(), self._bddq[i].copy()
        return tuple(np.array(x) for x in self._cmd)

    def reference_window(self) -> ReferenceWindow:
        """The next 0.25 s of the planned reference every 5 ms, from the last step (``Executor``)."""
        return self.executor.reference_window()

    def status(self) -> SimStatus:
        ex, c = self.executor, self.executor.counters
        return SimStatus(
            time_s=self.time_s,
            task_name=self.task.name,
            state=MODES.index(ex.mode),
            state_name=ex.mode,
            progress=ex.progress,
            nominal_time_s=ex.nominal_time_s,
            elapsed_s=ex.elapsed_s,
            stops=c.stops,
            watchdog_stops=c.watchdog_stops,
            late_stops=c.late_stops,
            ignored_stops=c.ignored_stops,
            tracking_error_rad=float(getattr(self.arm, "tracking_error_rad", 0.0)),
            max_tracking_error_rad=self.max_tracking_error_rad,
            done=ex.done,
            error=ex.error_reason,
            speed_override=ex.speed_override,
            override_note=ex.override_note,
        )

    # ----- inputs -------------------------------------------------------------------------------------
    def push_stop(self, trajectory, start_time_s: float | None = None) -> None:
        """A stop to take at ``start_time_s`` (t0 + t_r) [s]: a ``StopTrajectory``, a ``Quintic`` (its
        duration is t_s) or a ``StopRequest`` (then ``start_time_s`` may be omitted)."""
        if start_time_s is None and not isinstance(trajectory, StopRequest):
            raise ValueError("push_stop needs start_time_s unless given a StopRequest")
        request = StopRequest.from_trajectory(trajectory, start_time_s if start_time_s is not None else 0.0)
        self._drop_block()
        self.executor.push_stop(request)

    def push_status(self, clear_to_resume: bool, stamp_s: float | None = None) -> None:
        """A supervisor status (``SafetyStatus.clear_to_resume``) stamped ``stamp_s`` [s] (default: now)."""
        self._drop_block()
        self.executor.push_status(clear_to_resume, self.time_s if stamp_s is None else float(stamp_s))

    def push_override(self, alpha, start_time_s: float | None = None) -> None:
        """A speed override alpha from ``start_time_s`` (t0 + t_r) [s] (default: now); ``Executor.push_override``."""
        self._drop_block()
        self.executor.push_override(alpha, self.time_s if start_time_s is None else float(start_time_s))

    def scaling_preview(self):
        """The planned rate of the running task (``Executor.scaling_preview``; None when not running)."""
        return self.executor.scaling_preview()

    def inject_command(
        self, q: np.ndarray, dq: np.ndarray | None = None, ddq: np.ndarray | None = None
    ) -> None:
        """Send ``q`` (and feed-forwards) instead of the executor's command at the next step: fault injection
        for tests of the libfranka-like checks."""
        self._drop_block()
        z = np.zeros(self.limits.nq)
        self._inject = (
            np.asarray(q, float),
            z if dq is None else np.asarray(dq, float),
            z if ddq is None else ddq,
        )

    # ----- stepping -----------------------------------------------------------------------------------
    def step(self) -> None:
        """Advance the simulation by one period (1 ms)."""
        if self._i >= self._n:
            self._refill()
        i = self._i
        if i == self._bad:
            self._to_error(i)
        elif self._kinematic:
            self.arm.track(self._bq[i], self._bdq[i], self._bddq[i])
        else:
            arm = self.arm
            arm.track(self._bq[i], self._bdq[i], self._bddq[i])
            if arm.tracking_error_rad > self.max_tracking_error_rad:
                self.max_tracking_error_rad = arm.tracking_error_rad
        self._i = i + 1
        self.executor.tick += 1

    def advance(self, n_steps: int, record: bool = False) -> Trace | None:
        """``n_steps`` periods; with ``record``, the per-tick trace of commands and measured states."""
        if not record:
            for _ in range(int(n_steps)):
                self.step()
            return None
        n = int(n_steps)
        t, mode, s = np.empty(n), np.empty(n, dtype=np.int8), np.empty(n)
        arrays = [np.empty((n, self.limits.nq)) for _ in range(6)]
        for k in range(n):
            self.step()
            t[k] = self.time_s
            mode[k] = self._mode_index
            s[k] = self.executor.nominal_time_s
            qc, dqc, ddqc = self.command()
            arm = self.arm
            for arr, value in zip(arrays, (qc, dqc, ddqc, arm.q, arm.dq, arm.effort()), strict=True):
                arr[k] = value
        return Trace(t, mode, s, *arrays)

    def run_until_done(self, max_time_s: float = 600.0, status_period_s: float | None = None) -> float:
        """Step until done or in error (at most ``max_time_s`` of task time); with ``status_period_s``,
        push a clear status every period as an always-clear supervisor would. Returns the task time."""
        period = None if status_period_s is None else max(int(round(status_period_s / self.dt_s)), 1)
        end = int(round(max_time_s / self.dt_s))
        while not (self.done or self.in_error) and self.tick < end:
            if period is not None and self.tick % period == 0:
                self.push_status(True, self.time_s)
            self.step()
        return self.time_s

    # ----- internals ----------------------------------------------------------------------------------
    @property
    def _mode_index(self) -> int:
        return MODES.index(self.executor.mode)

    def _drop_block(self) -> None:
        """Forget the planned commands after the last step (an input may change them)."""
        if self._block is not None:
            self.monitor.accept(self._bq[: self._i])
            if self._i > 0:
                i = self._i - 1
                self._cmd = (self._bq[i], self._bdq[i], self._bddq[i])
        self._block = None
        self._i = self._n = 0

    def _refill(self) -> None:
        self._drop_block()
        if self._inject is not None:
            q, dq, ddq = self._inject
            self._inject = None
            block = Block(
                self.tick + 1, self.executor.mode, q[None].copy(), dq[None].copy(), np.array(ddq)[None]
            )
        else:
            block = self.executor.next_block(BLOCK_TICKS)
        self._block = block
        self._bq, self._bdq, self._bddq = block.q, block.dq, block.ddq
        self._i, self._n = 0, block.n
        self._bad = -1
        if self.executor.mode != ERROR:
            violation = self.monitor.check(block.q)
            if violation is not None:
                self._bad = violation.index
                self._pending_violation = violation
        if not self._kinematic and not self.arm.finite and self.executor.mode != ERROR:
            self.executor.fail("simulation diverged: non-finite joint state", np.zeros(self.limits.nq))
            self.arm.hold()

    def _to_error(self, i: int) -> None:
        """The command at row ``i`` was rejected: the robot holds where it is (libfranka reflex)."""
        violation = self._pending_violation
        self.violation = violation
        self.arm.hold()
        self.executor.fail(violation.reason, np.array(self.arm.q))
        # the rest of the block is the old plan: hold from the next step on
        self._bq = np.tile(self.arm.q, (self._n, 1))
        self._bdq = np.zeros((self._n, self.limits.nq))
        self._bddq = np.zeros((self._n, self.limits.nq))
        self._n = i + 1  # refill (with the error hold) at the next step
        self._bad = -1


def _dynamic_models(model, config: ArmConfig):
    """Plant and controller RobotModels with their friction models (reusing ``model`` where it fits; the
    Panda's without one)."""
    from ssm_supervisor.robot_model import RobotModel

    def make(friction: str):
        if model is not None and model.friction == friction:
            return model
        if model is None:
            return RobotModel(DEFAULT_ROBOT, friction=friction)
        return RobotModel(model.description, friction=friction, inertials=model.inertials)

    plant = make(config.plant_friction)
    controller = (
        plant if config.controller_friction == config.plant_friction else make(config.controller_friction)
    )
    return plant, controller
