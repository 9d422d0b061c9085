"""The supervisor node's outputs as ROS messages (a part of the node shell, ``node``): the SafetyStatus of a
cycle and its markers (/ssm/markers: robot capsules and zones coloured by state, human capsules, the closest
pair, Approach 5's region and speeds). Message building only; every value comes from the cycle's
``StepOutput``. Apart from ``node`` to keep the node's module about its inputs, timing and publishing.
"""

from __future__ import annotations

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point
from ssm_interfaces.msg import SafetyStatus
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from ssm_common import ros_time
from ssm_supervisor import topics
from ssm_supervisor.capsule_markers import capsule_cylinder, contact_label

# Zone colours by supervisor state (clear, stop, hold, fault), RGBA.
_STATE_COLOURS = ((0.1, 0.8, 0.2, 0.15), (0.9, 0.1, 0.1, 0.25), (0.95, 0.7, 0.1, 0.2), (0.6, 0.0, 0.6, 0.3))


def s_to_stamp(t_s: float) -> Time:
    """A time [s] as a builtin_interfaces/Time (``ssm_common.ros_time``)."""
    return ros_time.s_to_stamp(t_s, Time)


def safety_status(out, p, t0_s: float, reaction_ms: float, cycle_ms: float, exceeded: bool) -> SafetyStatus:
    """The SafetyStatus of one cycle (``StepOutput`` ``out`` of the parameters ``p``, at t0)."""
    r = out.result
    reason = r.reason
    if out.hold_reason:
        reason = f"{out.hold_reason}; {reason}"
    status = SafetyStatus(
        approach=p.approach,
        solver=r.solver,
        state=out.state_code,
        state_name=out.state_name,
        stop_requested=out.stop_requested,
        clear_to_resume=out.clear_to_resume,
        stops_requested=out.stops_requested,
        stop_time_s=float(r.stop_time_s),
        reaction_time_s=p.timing.reaction_time_s,
        capsule_names=list(r.capsule_names),
        zone_radius_m=[float(x) for x in r.zone_radius_m],
        separation_m=[float(x) for x in r.separation_m],
        people=int(r.people),
        min_distance_m=float(r.min_distance_m),
        min_clearance_m=float(r.min_clearance_m),
        min_zone_margin_m=float(r.min_zone_margin_m),
        solve_time_ms=float(r.solve_time_s * 1e3),
        cycle_time_ms=cycle_ms,
        skeleton_age_ms=float(r.skeleton_age_s * 1e3),
        joint_state_age_ms=float(r.joint_state_age_s * 1e3),
        reaction_ms=reaction_ms,
        reaction_budget_exceeded=exceeded,
        binding_limit=r.binding_limit,
        reason=reason,
        speed_override=float(out.speed_override),
    )
    status.header.stamp = s_to_stamp(t0_s)
    status.header.frame_id = topics.BASE_FRAME
    if r.closest is not None:
        c = r.closest
        status.closest_robot_capsule, status.closest_human_capsule = c.robot_capsule, c.human_capsule
        status.closest_person_id = c.person_id
        status.closest_body_region = c.body_region
        status.closest_permissible_speed_m_s = float(c.permissible_speed_m_s)
        status.closest_robot_speed_m_s = float(c.robot_speed_m_s)
        status.closest_point_robot = Point(x=float(c.point_robot_m[0]), y=float(c.point_robot_m[1]),
                                           z=float(c.point_robot_m[2]))  # fmt: skip
        status.closest_point_human = Point(x=float(c.point_human_m[0]), y=float(c.point_human_m[1]),
                                           z=float(c.point_human_m[2]))  # fmt: skip
    return status


def cycle_markers(out, t0_s: float, approach: str) -> MarkerArray:
    """/ssm/markers of one cycle: the robot capsules and their zones (coloured by state), the human capsules,
    the closest pair, and for Approach 5 its region and speeds (``capsule_markers.contact_label``)."""
    r = out.result
    stamp = s_to_stamp(t0_s)
    markers: list[Marker] = []
    zone_colour = _STATE_COLOURS[out.state_code]
    for k, name in enumerate(r.capsule_names):
        a, b = r.robot_segments_m[k]
        if not (np.isfinite(a).all() and np.isfinite(b).all()):
            continue
        markers += _capsule(stamp, "robot", k, a, b, float(r.robot_radius_m[k]), (0.2, 0.4, 0.9, 0.8))
        if np.isfinite(r.zone_radius_m[k]):
            markers += _capsule(stamp, f"zone_{name}", k, a, b, float(r.zone_radius_m[k]), zone_colour)
    humans = r.humans
    for j in range(humans.count):
        a, b = humans.segments_m[j]
        markers += _capsule(stamp, "human", j, a, b, float(humans.radii_m[j]), (0.95, 0.5, 0.1, 0.8))
    line = Marker(ns="closest_pair", id=0, type=Marker.LINE_LIST, action=Marker.DELETE)
    line.header.stamp, line.header.frame_id = stamp, topics.BASE_FRAME
    if r.closest is not None:
        line.action = Marker.ADD
        line.scale.x = 0.01
        line.color = ColorRGBA(r=1.0, g=1.0, b=1.0, a=1.0)
        line.points = [Point(x=float(v[0]), y=float(v[1]), z=float(v[2]))
                       for v in (r.closest.point_robot_m, r.closest.point_human_m)]  # fmt: skip
    markers.append(line)
    if approach == "pfl_scaling":  # Approach 5: the closest pair's region and speeds
        label = Marker(ns="closest_pair_limit", id=0, type=Marker.TEXT_VIEW_FACING, action=Marker.DELETE)
        label.header.stamp, label.header.frame_id = stamp, topics.BASE_FRAME
        if r.closest is not None:
            label.action, label.text = Marker.ADD, contact_label(r.closest)
            p = r.closest.point_human_m
            label.pose.position = Point(x=float(p[0]), y=float(p[1]), z=float(p[2]) + 0.15)
            label.pose.orientation.w, label.scale.z = 1.0, 0.06
            label.color = ColorRGBA(r=1.0, g=1.0, b=1.0, a=1.0)
        markers.append(label)
    clear_old = Marker(ns="human", action=Marker.DELETEALL)
    return MarkerArray(markers=[clear_old, *markers]) if humans.count == 0 else MarkerArray(markers=markers)


def _capsule(stamp: Time, ns: str, index: int, a, b, radius_m: float, rgba) -> list[Marker]:
    """A capsule as a cylinder and two spheres (ids 3 index .. 3 index + 2 in namespace ``ns``)."""
    centre, quat, length = capsule_cylinder(a, b)
    colour = ColorRGBA(r=rgba[0], g=rgba[1], b=rgba[2], a=rgba[3])
    out = []
    shapes = ((Marker.CYLINDER, centre, length), (Marker.SPHERE, a, 0.0), (Marker.SPHERE, b, 0.0))
    for i, (kind, position, height) in enumerate(shapes):
        m = Marker(ns=ns, id=3 * index + i, type=kind, action=Marker.ADD, color=colour)
        m.header.stamp, m.header.frame_id = stamp, topics.BASE_FRAME
        m.pose.position = Point(x=float(position[0]), y=float(position[1]), z=float(position[2]))
        if kind == Marker.CYLINDER:
            m.pose.orientation.x, m.pose.orientation.y, m.pose.orientation.z, m.pose.orientation.w = (
                float(x) for x in quat
            )
        else:
            m.pose.orientation.w = 1.0
        m.scale.x = m.scale.y = 2.0 * radius_m
        m.scale.z = height if kind == Marker.CYLINDER else 2.0 * radius_m
        out.append(m)
    return out
