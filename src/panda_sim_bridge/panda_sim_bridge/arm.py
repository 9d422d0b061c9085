"""The simulated arm: how the measured joint state follows the 1 kHz commands.

Two models, selectable:
- ``KinematicArm``: ideal tracking, measured = commanded (effort = inverse dynamics of the command when a
  robot model is given, else zeros).
- ``DynamicArm``: the robot's rigid-body dynamics (``ssm_supervisor.robot_model.RobotModel``, Pinocchio ABA)
  driven by a joint-space computed-torque tracking controller at 1 kHz:

      tau = RNEA_ctrl(q, dq, ddq_d + Kp (q_d - q) + Kd (dq_d - dq))       (inverse-dynamics feed-forward
                                                                          + PD, gravity included)
      tau <- clip(tau, tau_prev -+ dtau_max dt), then clip(tau, -+ tau_max)  (Table II saturations)
      ddq = ABA_plant(q, dq, tau);  dq += ddq h;  q += dq h       (semi-implicit Euler, h = dt / substeps)

  With the controller's model equal to the plant's, the closed loop is e'' + Kd e' + Kp e = 0 per joint,
  independent of the (small) link inertias, so it stays stable at 1 kHz; a different friction model in the
  plant (``plant_friction``) than in the controller gives a realistic tracking error. The torque is held
  over the period (zero-order hold), the plant may integrate with substeps. (q_d, dq_d, ddq_d) is the desired
  state at the start of the period (the previous command, a real 1 kHz loop's one-period delay), so the state
  measured at the end of the period is close to the command for that instant (error O(jerk dt^2) plus
  friction mismatch and saturation effects).

In the error state (a command rejected by ``command_check``) the arm is held: position frozen, velocity 0,
effort = gravity (brakes).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ArmConfig:
    """Arm simulation parameters."""

    mode: str = "kinematic"  # "kinematic" (ideal tracking) or "dynamic"
    kp_1_s2: float = 3600.0  # computed-torque stiffness Kp [1/s^2] (omega = 60 rad/s, ~10 Hz)
    kd_1_s: float = 120.0  # damping Kd = 2 zeta omega [1/s], zeta = 1 (critically damped)
    plant_friction: str = "none"  # friction of the simulated robot: "none", "viscous_coulomb", "gaz"
    controller_friction: str = "none"  # friction the controller compensates
    substeps: int = 1  # plant integration steps per 1 ms period
    torque_rate_limit: bool = (
        True  # saturate |dtau/dt| at the robot's dtau_max (the Panda's Table II: 1000 Nm/s)
    )


class KinematicArm:
    """Ideal tracking: the measured state is the command of the period."""

    def __init__(self, q0: np.ndarray, model=None):
        self.q = np.array(q0, dtype=float)
        self.dq = np.zeros_like(self.q)
        self.tau = np.zeros_like(self.q) if model is None else model.gravity(self.q)
        self.model = model
        self.tracking_error_rad = 0.0

    def track(self, q_c: np.ndarray, dq_c: np.ndarray, ddq_c: np.ndarray) -> None:
        self.q = q_c
        self.dq = dq_c
        self._ddq = ddq_c
        self.tau = None  # computed on demand

    def effort(self) -> np.ndarray:
        """Joint torques [Nm]: inverse dynamics of the current command (zeros without a model)."""
        if self.tau is None:
            if self.model is None:
                self.tau = np.zeros_like(self.q)
            else:
                self.tau = self.model.rnea_unchecked(self.q, self.dq, self._ddq)
        return self.tau

    def hold(self) -> None:
        self.q = np.array(self.q, dtype=float)
        self.dq = np.zeros_like(self.q)
        self.tau = np.zeros_like(self.q) if self.model is None else self.model.gravity(self.q)


class DynamicArm:
    """Forward dynamics under the computed-torque controller (module docstring)."""

    def __init__(self, q0: np.ndarray, plant, controller, config: ArmConfig, dt_s: float):
        self.plant, self.controller, self.config = plant, controller, config
        self.dt_s = float(dt_s)
        self.h = self.dt_s / max(int(config.substeps), 1)
        self.q = np.array(q0, dtype=float)
        self.dq = np.zeros_like(self.q)
        self.tau = controller.rnea_unchecked(self.q, self.dq, np.zeros_like(self.q))
        self._desired = (
            self.q.copy(),
            np.zeros_like(self.q),
            np.zeros_like(self.q),
        )  # at rest where it starts
        limits = plant.limits
        self._tau_max = np.asarray(limits.tau_max, dtype=float)
        self._dtau_step = np.asarray(limits.dtau_max, dtype=float) * self.dt_s
        self._kp, self._kd = float(config.kp_1_s2), float(config.kd_1_s)
        self._fd = _forward_dynamics(plant)
        self._substeps = max(int(config.substeps), 1)
        self._rnea = controller.rnea_unchecked
        self.tracking_error_rad = 0.0  # max |q_c - q| of the last period
        self.saturated_ticks = 0  # periods in which a torque or torque-rate saturation was active
        self._held = False

    def track(self, q_c: np.ndarray, dq_c: np.ndarray, ddq_c: np.ndarray) -> None:
        """One period: the controller acts on the state at the period's start and the desired state for that
        instant (the previous command); the plant then reaches about (q_c, dq_c) at the period's end."""
        if self._held:
            return
        q, dq = self.q, self.dq
        qd, dqd, ddqd = self._desired
        a_ref = ddqd + self._kp * (qd - q) + self._kd * (dqd - dq)
        raw = self._rnea(q, dq, a_ref)
        tau = raw
        if self.config.torque_rate_limit:
            tau = np.minimum(np.maximum(tau, self.tau - self._dtau_step), self.tau + self._dtau_step)
        tau = np.minimum(np.maximum(tau, -self._tau_max), self._tau_max)
        if not (tau == raw).all():
            self.saturated_ticks += 1
        h = self.h
        for _ in range(self._substeps):
            ddq = self._fd(q, dq, tau)
            ddq *= h
            dq += ddq
            q += dq * h
        self.tau = tau
        self._desired = (q_c, dq_c, ddq_c)
        self.tracking_error_rad = float(np.abs(q_c - q).max())

    def effort(self) -> np.ndarray:
        return self.tau

    @property
    def finite(self) -> bool:
        return bool(np.all(np.isfinite(self.q)) and np.all(np.isfinite(self.dq)))

    def hold(self) -> None:
        self._held = True
        self.dq = np.zeros_like(self.q)
        self.tau = self.plant.gravity(self.q) if self.finite else np.zeros_like(self.q)


def _forward_dynamics(plant):
    """ddq = ABA(q, dq, tau - friction(dq)) without per-call input checks (the arm's arrays are valid).

    Uses ``RobotModel.forward_dynamics_unchecked`` when the model has it, else Pinocchio's ABA on the model's
    own Pinocchio model and data (same equation as ``RobotModel.forward_dynamics``).
    """
    fn = getattr(plant, "forward_dynamics_unchecked", None)
    if fn is not None:
        return fn
    import pinocchio

    model, data = plant.model, plant.data
    if plant.friction == "none":
        return lambda q, dq, tau: pinocchio.aba(model, data, q, dq, tau).copy()
    return lambda q, dq, tau: pinocchio.aba(model, data, q, dq, tau - plant.friction_torque(dq)).copy()
