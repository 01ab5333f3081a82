# planning.py - the homing-path figures and the Dubins comparison (paper Figs. 3, 4 and 13)
"""Planner checks that need no co-simulation: candidate paths, lengths against Dubins."""
from collections.abc import Sequence
import json
import math
from pathlib import Path
import time
from typing import Any

from auvdock_guidance.docking_judgement import docking_possible
from auvdock_guidance.dubins import dubins_shortest
from auvdock_guidance.homing_path import path_with_tangent_lengths, plan_homing_path, unit_vector

from .safe_io import PathLike

__all__ = ["BENCH_POSES", "random_poses", "dubins_comparison", "candidate_paths", "planning_report"]

RHO = 6.0
# fixed planar goals (x north, y east [m], heading [deg]); start at the origin heading north
BENCH_POSES = ((60, 0, 0), (40, 20, 0), (30, 30, 90), (50, -20, 90), (20, 10, 180),
               (100, 40, -45), (15, 0, 180), (80, -30, 30))


def random_poses(n: int = 200, seed: int = 2026,
                 distance: tuple[float, float] = (10.0, 150.0)) -> list:
    """n planar goals (x, y [m], heading [deg]) about a start at the origin heading north:
    distance uniform in ``distance``, bearing and heading uniform (seeded, reproducible)."""
    import numpy as np
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        d, b, h = rng.uniform(*distance), rng.uniform(-math.pi, math.pi), rng.uniform(-180.0, 180.0)
        out.append((d * math.cos(b), d * math.sin(b), h))
    return tuple(out)


def dubins_comparison(poses: Sequence = BENCH_POSES, depth: float = 10.0, **settings: Any) -> list:
    """SQP path length, its minimum radius and planning time against the Dubins bound, per pose.

    ``settings`` are passed to :func:`plan_homing_path` (fields of ``PlannerSettings``).
    """
    rows = []
    for x, y, h in poses:
        t = time.perf_counter()
        path = plan_homing_path([0, 0, depth], [1, 0, 0], [x, y, depth],
                                unit_vector(math.radians(h)), RHO, **settings)
        dt = time.perf_counter() - t
        bound = dubins_shortest((0, 0, 0), (x, y, math.radians(h)), RHO)
        rows.append({"goal": [x, y, h], "sqp_length_m": path.length, "dubins_m": bound[0],
                     "dubins_word": bound[1], "ratio": path.length / bound[0],
                     "min_radius_m": path.min_radius,
                     "segments": len(getattr(path, "segments", ())),
                     "fallback": bool(getattr(path, "fallback", False)),
                     "feasible": path.success, "plan_time_s": dt})
    return rows


def candidate_paths() -> dict:
    """The paper's P1, P2 (tangents too short: shorter but tighter than 6 m) and P3 (SQP)."""
    p0, t0, p1, t1 = [0, 0, 10], [1, 0, 0], [40, 20, 10], [1, 0, 0]
    D = math.hypot(40, 20)
    return {"P1": path_with_tangent_lengths(p0, t0, p1, t1, 0.3 * D, 0.3 * D, RHO),
            "P2": path_with_tangent_lengths(p0, t0, p1, t1, 0.5 * D, 0.5 * D, RHO),
            "P3": plan_homing_path(p0, t0, p1, t1, RHO, segments=(1,))}


def planning_report(out_dir: PathLike) -> tuple[list, list]:
    """Write Figs. 3, 4, 13 and ``dubins_comparison.json`` into ``out_dir``; return the rows."""
    from .plots import plot_homing_candidates, plot_judgement
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    files = plot_homing_candidates(candidate_paths(), RHO, out_dir)
    cases = {"possible": ([0, 0, 10], [1, 0.2, 0], [10, 0, 10]),
             "not possible": ([0, 0, 10], [0.3, 1, 0], [8, 0, 10])}
    files += plot_judgement({k: (p, d, t, docking_possible(p, d, t, RHO)[1]["XY"])
                             for k, (p, d, t) in cases.items()}, RHO, out_dir)
    rows = dubins_comparison()
    (out_dir / "dubins_comparison.json").write_text(json.dumps(rows, indent=2))
    return rows, files + [out_dir / "dubins_comparison.json"]
