"""Approach 5's sampling of the robot's speed: how much faster the robot can be between two quadrature nodes
than at the faster of the two (``ssm_supervisor.pfl_zones``, "Sampling"; the source of ``contact.speed_margin``).

For states of the nominal Test A and Test B tasks every 50 ms (``bench/supervisor.py``'s ``task``), the
horizon of one Approach 5 check: the lead motion along the task over [t0, t0 + L] (L = T + t_r = 0.1 s), then
the stop the next cycle would plan from the state at t0 + L (optimal_exact, the packaged pfl_scaling.yaml).
Each robot capsule's end-point speed v_k(t) is evaluated at the check's nodes (8 Gauss-Legendre nodes on the
lead, 4 + 4 on the stop) and densely (every 0.5 ms). For every interval between consecutive nodes (and from
the last node to the end of the stop), the ratio max v_k(t) / max(v_k at its two ends) is taken where the
speed matters (max v_k(t) >= ``--min-speed``, 0.25 m/s, below the smallest v_perm of 0.288 m/s). A margin m
covers the sampling when (1 - m) x that ratio <= 1, i.e. m >= 1 - 1 / ratio.

Writes build/bench/pfl_sampling.json (``--out``): the largest ratio, its percentiles, the margin it needs and
the packaged margin. Run: ``.venv/bin/python bench/pfl_sampling.py`` (about a minute; ``--states N``).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "bench"))
OUT = ROOT / "build" / "bench" / "pfl_sampling.json"
DENSE_STEP_S = 5e-4


def _speeds(model, q, dq) -> np.ndarray:
    from ssm_supervisor.zones import endpoint_speed

    return endpoint_speed(np.asarray(model.capsule_velocities_batch(np.atleast_2d(q), np.atleast_2d(dq))))


def horizon_ratios(states: int, min_speed: float) -> list[float]:
    """The ratio of every node interval of every state's horizon (module docstring)."""
    from supervisor import task  # bench/supervisor.py

    from ssm_bringup.config import config_path
    from ssm_supervisor.params import load_params
    from ssm_supervisor.robot_model import PandaModel
    from ssm_supervisor.stop_time import make_strategy
    from ssm_supervisor.zones import gauss_legendre, stop_quadrature

    params = load_params(config_path("pfl_scaling.yaml"))
    model = PandaModel(friction=params.stop_time.friction)
    strategy = make_strategy(params.strategy_name, model, params.stop_time)
    lead, nodes = params.lead_time_s, params.zones.quadrature_nodes
    ratios = []
    for key in ("A", "B"):
        state = task(key)
        for i in range(states // 2):
            t0 = 0.05 * i
            stop = strategy.solve(*state(t0 + lead), params.stop_time.t_s_wc_s).trajectory
            lead_nodes = gauss_legendre(0.0, lead, nodes)[0]
            stop_nodes = stop_quadrature(stop.stop_time_s, nodes)[0]
            node_t = np.concatenate((lead_nodes, lead + stop_nodes, [lead + stop.stop_time_s]))
            dense_t = np.arange(0.0, lead + stop.stop_time_s + DENSE_STEP_S / 2, DENSE_STEP_S)
            q, dq = [], []
            for t in np.concatenate((node_t, dense_t)):
                if t <= lead:
                    qi, dqi, _ = state(t0 + t)
                else:
                    qs, dqs, _ = stop.state(np.array([t - lead]))
                    qi, dqi = qs[0], dqs[0]
                q.append(qi)
                dq.append(dqi)
            v = _speeds(model, np.array(q), np.array(dq))  # (nodes + dense, k)
            v_node, v_dense = v[: node_t.size], v[node_t.size :]
            for j in range(node_t.size - 1):
                inside = (dense_t >= node_t[j]) & (dense_t <= node_t[j + 1])
                peak = v_dense[inside].max(axis=0)
                ends = np.maximum(v_node[j], v_node[j + 1])
                keep = peak >= min_speed
                ratios.extend((peak[keep] / np.maximum(ends[keep], 1e-12)).tolist())
    return ratios


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--states", type=int, default=400, help="states (half Test A, half Test B; default 400)")
    ap.add_argument("--min-speed", type=float, default=0.25, help="speeds that matter [m/s] (default 0.25)")
    ap.add_argument("--out", type=Path, default=OUT)
    args = ap.parse_args(argv)
    from ssm_bringup.config import config_path
    from ssm_supervisor.params import load_params

    ratios = np.array(horizon_ratios(args.states, args.min_speed))
    worst = float(ratios.max()) if ratios.size else 1.0
    packaged = load_params(config_path("pfl_scaling.yaml")).contact.speed_margin
    doc = {
        "states": args.states,
        "intervals": int(ratios.size),
        "min_speed_m_s": args.min_speed,
        "max_ratio": worst,
        "p99_ratio": float(np.percentile(ratios, 99)) if ratios.size else 1.0,
        "p50_ratio": float(np.percentile(ratios, 50)) if ratios.size else 1.0,
        "margin_needed": max(0.0, 1.0 - 1.0 / worst),
        "packaged_speed_margin": packaged,
        "covered": (1.0 - packaged) * worst <= 1.0,
        "load_average": list(os.getloadavg()),
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(doc, indent=1) + "\n")
    print(
        f"pfl sampling: {doc['intervals']} node intervals, speed between nodes / faster end: max {worst:.4f}, "
        f"p99 {doc['p99_ratio']:.4f}; margin needed {doc['margin_needed']:.4f}, packaged {packaged} "
        f"({'covered' if doc['covered'] else 'NOT covered'}) -> {args.out}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
