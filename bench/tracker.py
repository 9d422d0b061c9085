"""Benchmark of the human tracker (human_tracker): calibration accuracy, keypoint accuracy, source speed.

1. **calibration**: the simulated ArUco procedure (``calibration.simulate_calibration``: 30 rendered frames,
   0.5 px corner noise, 3 touches per corner with 1 mm noise, a 0.20 m DICT_4X4_50 marker) from cameras
   1-2 m from the marker (random poses, seeds 0..N-1). ``calibration_error_mm`` / ``_deg``: mean error of
   the camera pose in panda_link0 (position of the optical centre, rotation angle); also the mean error
   of points of the robot's workspace mapped through the estimated instead of the true transform.
2. **keypoints at 2 m**: three participants walking back and forth on a 1.0 m line seen by a camera 2 m
   away (neck depth 1.8-2.2 m; the marker 2.0 m from it), 10 s each. ``keypoint_median_error_m_at_2m``: median 3D error in
   panda_link0 of the keypoints the supervisor uses (confidence >= 0.5, its default ``min_confidence``).
   Contributions: the same with only one error source switched on (depth noise, 2D detector noise,
   calibration) or with the surface-to-joint compensation off (body surface vs joint centre).
3. **speed**: 30 s of Test A from ``SyntheticSource``, frame by frame at 30 fps as a caller would read it:
   ``synthetic_speedup`` (true keypoints) and ``synthetic_camera_speedup`` (camera pipeline), wall time
   (CPU time of this process alongside, since the machine is shared).
4. **paths**: with the cell's default camera (data/camera.yaml), the median keypoint error and the share
   of frames whose trunk keypoints (neck, both hips) are all usable, on Test A and Test B.
5. **rig** (issue 24): with 1 and with 2 cameras of data/cameras.yaml (each calibrated from its own ArUco
   view, fused, bounded), 6 participants x 15 s per test: the p99 error of keypoints with confidence
   >= 0.5, overall and per distance band of the nearest used camera, the share of frames with an arm or
   the trunk missing, the keypoint bound's coverage; each camera's calibration error (6 seeds).

Writes build/bench/tracker.json. Run: ``.venv/bin/python bench/tracker.py [--seeds 10]``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from pathlib import Path

import numpy as np

from human_tracker import calibration as cal
from human_tracker import camera as cam
from human_tracker.participants import cohort
from human_tracker.paths import HumanPath
from human_tracker.sources import SyntheticSource
from ssm_supervisor.keypoints import KEYPOINT_INDEX
from ssm_supervisor.robot_model import PandaModel

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "build" / "bench" / "tracker.json"
MIN_CONFIDENCE = 0.5  # the supervisor's capsules.min_confidence (ssm_bringup configs)
# A camera to the right of the table, 2.0 m from the marker and 1.8-2.2 m from a walker going back and forth
# on a 1.0 m line 0.3 m in front of the table (both fully in view; found by a grid search over poses).
BENCH_CAMERA = ([2.2, -0.7, 0.60], [0.2, -1.2, 0.0])  # position, look-at [m] in panda_link0
BENCH_PATH = HumanPath(name="bench_2m", kind="shuttle", start_xy_m=(0.3, -1.1), end_xy_m=(0.3, -2.1))


def camera_near_marker(seed: int, config: cal.CalibrationConfig) -> np.ndarray:
    """A camera 1-2 m from the marker, 30-60 deg above the table, in front of the robot, looking at it."""
    rng = np.random.default_rng(seed + 100)
    d = rng.uniform(1.0, 2.0)
    el, az = np.deg2rad(rng.uniform(30, 60)), np.deg2rad(rng.uniform(-150, -30))
    centre = config.t_base_marker[:3, 3]
    pos = centre + d * np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
    return cam.look_at(pos, centre + rng.normal(0.0, 0.1, 3))


def workspace_points() -> np.ndarray:
    """A grid over the robot's workspace and the human's reach of it (panda_link0) [m]."""
    x, y, z = np.meshgrid(np.linspace(-0.6, 0.7, 6), np.linspace(-1.3, 0.3, 6), np.linspace(-0.2, 0.8, 4))
    return np.stack([x.ravel(), y.ravel(), z.ravel()], axis=1)


def bench_calibration(seeds: int, model: PandaModel) -> dict:
    config = cal.load_calibration_config()
    intr = cam.load_camera()[0].intrinsics
    pts = workspace_points()
    rows = []
    for seed in range(seeds):
        t_true = camera_near_marker(seed, config)
        r = cal.simulate_calibration(t_true, intr, seed, config, model)
        e_m, e_rad = cal.pose_error(r.t_base_cam, t_true)
        cm_m, cm_rad = cal.pose_error(r.t_cam_marker, cam.invert_transform(t_true) @ config.t_base_marker)
        mb_m, mb_rad = cal.pose_error(r.t_base_marker, config.t_base_marker)
        mapped = cam.transform_points(r.t_base_cam @ cam.invert_transform(t_true), pts)
        rows.append(
            {
                "camera_distance_m": float(np.linalg.norm(t_true[:3, 3] - config.t_base_marker[:3, 3])),
                "error_mm": 1000 * e_m,
                "error_deg": float(np.rad2deg(e_rad)),
                "camera_to_marker_mm": 1000 * cm_m,
                "camera_to_marker_deg": float(np.rad2deg(cm_rad)),
                "marker_to_base_mm": 1000 * mb_m,
                "marker_to_base_deg": float(np.rad2deg(mb_rad)),
                "workspace_mm": float(1000 * np.mean(np.linalg.norm(mapped - pts, axis=1))),
                "touch_rms_mm": 1000 * r.touch_rms_m,
                "reprojection_rms_px": r.reprojection_rms_px,
            }
        )
    mean = {k: float(np.mean([r[k] for r in rows])) for k in rows[0]}
    return {
        "calibration_error_mm": mean["error_mm"],
        "calibration_error_deg": mean["error_deg"],
        "calibration_error_mm_max": float(max(r["error_mm"] for r in rows)),
        "calibration_error_deg_max": float(max(r["error_deg"] for r in rows)),
        "calibration_workspace_error_mm": mean["workspace_mm"],
        "calibration_camera_to_marker_mm": mean["camera_to_marker_mm"],
        "calibration_camera_to_marker_deg": mean["camera_to_marker_deg"],
        "calibration_marker_to_base_mm": mean["marker_to_base_mm"],
        "calibration_marker_to_base_deg": mean["marker_to_base_deg"],
        "calibration_seeds": seeds,
        "calibration_setup": {
            "marker": dataclasses.asdict(config.marker),
            "procedure": dataclasses.asdict(config.synthetic),
            "camera_distance_m": [
                min(r["camera_distance_m"] for r in rows),
                max(r["camera_distance_m"] for r in rows),
            ],
        },
        "calibration_runs": rows,
    }


def median_error(src: SyntheticSource, frames: int, min_conf: float = MIN_CONFIDENCE) -> tuple[float, float]:
    """Median 3D error [m] of keypoints with confidence >= min_conf, and the share of such keypoints."""
    a = src.arrays(0, frames)
    use = a.confidence >= min_conf
    err = np.linalg.norm(a.keypoints_m - a.truth_m, axis=-1)
    return float(np.median(err[use])), float(use.mean())


def bench_keypoints_at_2m(model: PandaModel) -> dict:
    camera, _ = cam.load_camera()
    t_cam = cam.look_at(*BENCH_CAMERA)
    calib = cal.simulate_calibration(
        t_cam, camera.intrinsics, 0, cal.load_calibration_config(), model
    ).t_base_cam
    marker = cal.load_calibration_config().t_base_marker[:3, 3]
    no_noise = dataclasses.replace(
        camera.depth, rms_fraction_at_2m=0.0, hole_fraction=0.0, hole_cell_fraction=0.0
    )
    ideal = dataclasses.replace(
        camera,
        depth=no_noise,
        detector=dataclasses.replace(camera.detector, noise_px=0.0, miss_probability=0.0),
    )
    configs = {
        "ideal": (ideal, None),
        "depth_noise_only": (dataclasses.replace(ideal, depth=camera.depth), None),
        "detector_2d_noise_only": (dataclasses.replace(ideal, detector=camera.detector), None),
        "calibration_only": (ideal, calib),
        "surface_not_compensated": (
            dataclasses.replace(
                ideal, backprojection=dataclasses.replace(ideal.backprojection, surface_compensation=False)
            ),
            None,
        ),
        "full": (camera, calib),
    }
    people = cohort(3)
    out = {}
    for name, (model_cam, calibration) in configs.items():
        errs, shares = [], []
        for i, p in enumerate(people):
            src = SyntheticSource(
                p,
                BENCH_PATH,
                seed=i,
                camera_pipeline=True,
                camera=model_cam,
                t_base_cam=t_cam,
                calibration=calibration,
            )
            e, s = median_error(src, 300)
            errs.append(e)
            shares.append(s)
        out[name] = {"median_error_m": float(np.median(errs)), "usable_share": float(np.mean(shares))}
    truth = SyntheticSource(people[0], BENCH_PATH, t_base_cam=t_cam).arrays(0, 300).truth_m
    depth_m = cam.transform_points(cam.invert_transform(t_cam), truth[:, 0, KEYPOINT_INDEX["neck"]])[:, 2]
    return {
        "keypoint_median_error_m_at_2m": out["full"]["median_error_m"],
        "keypoint_error_contributions_m": {k: v["median_error_m"] for k, v in out.items()},
        "keypoint_usable_share_at_2m": out["full"]["usable_share"],
        "keypoint_setup": {
            "camera_position_m": BENCH_CAMERA[0],
            "camera_look_at_m": BENCH_CAMERA[1],
            "walker_neck_depth_m": [float(depth_m.min()), float(depth_m.max())],
            "marker_distance_m": float(np.linalg.norm(t_cam[:3, 3] - marker)),
            "min_confidence": MIN_CONFIDENCE,
            "depth_rms_at_2m_m": camera.depth.sigma_m(2.0),
        },
    }


def bench_speed() -> dict:
    p = cohort(1)[0]
    out = {}
    for key, pipeline in (("synthetic_speedup", False), ("synthetic_camera_speedup", True)):
        src = SyntheticSource(p, "test_A", seed=0, camera_pipeline=pipeline)
        src.frame(0)  # warm-up (imports, caches)
        src = SyntheticSource(p, "test_A", seed=0, camera_pipeline=pipeline)
        w0, c0 = time.perf_counter(), time.process_time()
        for k in range(900):  # 30 s at 30 fps
            src.frame_at(k / 30.0)
        wall, cpu = time.perf_counter() - w0, time.process_time() - c0
        out[key] = 30.0 / wall
        out[key + "_cpu"] = 30.0 / cpu
    return out


def bench_paths() -> dict:
    out = {}
    k = KEYPOINT_INDEX
    for path in ("test_A", "test_B"):
        errs, trunk = [], []
        for i, p in enumerate(cohort(4)):
            a = SyntheticSource(p, path, seed=i, camera_pipeline=True).arrays(0, 450)
            use = a.confidence >= MIN_CONFIDENCE
            errs.append(np.median(np.linalg.norm(a.keypoints_m - a.truth_m, axis=-1)[use]))
            trunk.append(
                np.mean(np.all(a.confidence[:, 0, [k["neck"], k["right_hip"], k["left_hip"]]] >= 0.5, axis=1))
            )
        out[path] = {"median_error_m": float(np.median(errs)), "trunk_usable_share": float(np.mean(trunk))}
    return {"default_camera_paths": out}


RIG_DISTANCE_EDGES_M = (0.0, 2.0, 2.5, 3.0, 3.5, 4.0, 5.0, float("inf"))
ARM_KEYPOINTS = (
    ("left_shoulder", "left_elbow", "left_wrist"),
    ("right_shoulder", "right_elbow", "right_wrist"),
)


def _missing_shares(conf: np.ndarray) -> tuple[float, float]:
    """Share of frames (conf (F, 18) of one person) with an arm missing (a shoulder, elbow or wrist of either
    side below MIN_CONFIDENCE) and with the trunk missing (no neck nor both shoulders, or a hip)."""
    k = KEYPOINT_INDEX
    ok = conf >= MIN_CONFIDENCE
    arm = np.zeros(conf.shape[0], bool)
    for side in ARM_KEYPOINTS:
        arm |= ~ok[:, [k[n] for n in side]].all(axis=1)
    neck = ok[:, k["neck"]] | (ok[:, k["left_shoulder"]] & ok[:, k["right_shoulder"]])
    trunk = ~(neck & ok[:, k["left_hip"]] & ok[:, k["right_hip"]])
    return float(arm.mean()), float(trunk.mean())


def bench_rig(participants: int = 6, frames: int = 450) -> dict:
    """With 1 and with 2 cameras of data/cameras.yaml (calibrated, fused, bounded), per test: the p99 error
    of keypoints with confidence >= 0.5 (all and per distance band of the nearest used camera), the share of
    frames with an arm / the trunk missing, the bound's coverage; and each camera's calibration error."""
    from human_tracker.cameras import calibration_errors, load_rig

    out: dict = {"rig_calibration": {}}
    for spec in load_rig().cameras:
        errs = [calibration_errors(spec, seed) for seed in range(participants)]
        out["rig_calibration"][spec.name] = {
            "error_mm": float(np.mean([1e3 * e for e, _ in errs])),
            "error_mm_max": float(max(1e3 * e for e, _ in errs)),
            "error_deg": float(np.mean([np.rad2deg(r) for _, r in errs])),
            "error_deg_max": float(max(np.rad2deg(r) for _, r in errs)),
            "marker_size_m": spec.calibration.marker.size_m,
            "seeds": participants,
        }
    for cameras in (1, 2):
        per_test = {}
        for path in ("test_A", "test_B"):
            err, depth, bound, arm, trunk = [], [], [], [], []
            for i, p in enumerate(cohort(participants)):
                a = SyntheticSource(p, path, seed=i, camera_pipeline=True, cameras=cameras).arrays(0, frames)
                use = a.confidence >= MIN_CONFIDENCE
                err.append(np.linalg.norm(a.keypoints_m - a.truth_m, axis=-1)[use])
                depth.append(a.depth_m[use])
                bound.append(a.uncertainty_m[use])
                am, tm = _missing_shares(a.confidence[:, 0])
                arm.append(am)
                trunk.append(tm)
            e, d, u = np.concatenate(err), np.concatenate(depth), np.concatenate(bound)
            bands = {}
            for lo, hi in zip(RIG_DISTANCE_EDGES_M[:-1], RIG_DISTANCE_EDGES_M[1:], strict=True):
                m = (d >= lo) & (d < hi)
                if m.sum() >= 100:
                    bands[f"{lo:.1f}-{hi:.1f}"] = {
                        "keypoints": int(m.sum()),
                        "p99_error_m": float(np.quantile(e[m], 0.99)),
                        "median_bound_m": float(np.median(u[m])),
                        "bound_coverage": float(np.mean(e[m] <= u[m])),
                    }
            per_test[path] = {
                "p99_error_m": float(np.quantile(e, 0.99)),
                "median_error_m": float(np.median(e)),
                "max_error_m": float(e.max()),
                "arm_missing_share": float(np.mean(arm)),
                "trunk_missing_share": float(np.mean(trunk)),
                "bound_coverage": float(np.mean(e <= u)),
                "median_bound_m": float(np.median(u)),
                "bands_by_camera_depth_m": bands,
            }
        out[f"rig_{cameras}_cameras"] = per_test
    out["rig_setup"] = {
        "participants": participants,
        "seconds": frames / 30.0,
        "min_confidence": MIN_CONFIDENCE,
    }
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=10, help="calibration seeds (camera poses)")
    args = ap.parse_args()
    model = PandaModel()
    t0 = time.perf_counter()
    result: dict = {}
    result.update(bench_calibration(args.seeds, model))
    result.update(bench_keypoints_at_2m(model))
    result.update(bench_speed())
    result.update(bench_paths())
    result.update(bench_rig())
    result["wall_s"] = time.perf_counter() - t0
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps(result, indent=2))
    print(f"calibration (mean of {args.seeds}, camera 1-2 m from a 0.20 m marker):")
    print(f"  camera pose error  {result['calibration_error_mm']:.1f} mm (max {result['calibration_error_mm_max']:.1f}),"
          f" {result['calibration_error_deg']:.3f} deg (max {result['calibration_error_deg_max']:.3f})")  # fmt: skip
    print(f"  camera-to-marker   {result['calibration_camera_to_marker_mm']:.1f} mm,"
          f" {result['calibration_camera_to_marker_deg']:.3f} deg; marker-to-base"
          f" {result['calibration_marker_to_base_mm']:.2f} mm, {result['calibration_marker_to_base_deg']:.3f} deg")  # fmt: skip
    print(f"  workspace points   {result['calibration_workspace_error_mm']:.1f} mm")
    print(
        f"keypoints at 2 m (confidence >= {MIN_CONFIDENCE}): median {100 * result['keypoint_median_error_m_at_2m']:.1f} cm"
    )
    for name, e in result["keypoint_error_contributions_m"].items():
        print(f"  {name:26s} {100 * e:.1f} cm")
    print(f"synthetic source: {result['synthetic_speedup']:.0f}x real time (true keypoints),"
          f" {result['synthetic_camera_speedup']:.0f}x with the camera pipeline"
          f" (CPU: {result['synthetic_speedup_cpu']:.0f}x, {result['synthetic_camera_speedup_cpu']:.0f}x)")  # fmt: skip
    for path, v in result["default_camera_paths"].items():
        print(f"default camera, {path}: median error {100 * v['median_error_m']:.1f} cm,"
              f" trunk usable in {100 * v['trunk_usable_share']:.0f} % of frames")  # fmt: skip
    for name, c in result["rig_calibration"].items():
        print(f"rig camera {name}: calibration {c['error_mm']:.1f} mm (max {c['error_mm_max']:.1f}),"
              f" {c['error_deg']:.2f} deg (max {c['error_deg_max']:.2f})")  # fmt: skip
    for n in (1, 2):
        for path, v in result[f"rig_{n}_cameras"].items():
            print(f"{n} camera(s), {path}: p99 {v['p99_error_m']:.3f} m, arm missing {100 * v['arm_missing_share']:.1f} %,"
                  f" trunk missing {100 * v['trunk_missing_share']:.1f} %, bound coverage"
                  f" {100 * v['bound_coverage']:.2f} %")  # fmt: skip
    print(f"-> {OUT.relative_to(ROOT)} ({result['wall_s']:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
