"""What a wrong belief of the floor costs, in a sweep's report: the runs of a law that believes
the slope (it takes the normal's ``n1``, ``n2``: ``los-slope``) whose believed floor
(``controller.slope_deg``, ``controller.slope_azimuth_deg``) is not the ground's.

Such a law feeds gravity's moment forward for the floor it believes; the error of that
feedforward, m g r |n_believed - n| to first order, is left for its position loop to hold, as
an offset. So the final position error should grow in proportion to the angle between the
believed and the true normal, whatever the start. The section gives that angle's bins with the
runs' final errors, and the error per degree: the median over the runs of error / angle, with
the spread, from the rows alone.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .. import ground
from ..control import registry
from .page import esc, table

MIN_ANGLE_DEG = 0.05  # below this the belief is the floor's, as far as the cost per degree goes


def _values(cols: dict[str, np.ndarray], spec: dict[str, Any], key: str, default: float | None
            ) -> np.ndarray:
    """Per run, a scalar key: its column, else [set], else the base's (NaN where None)."""
    if key in cols:
        return cols[key].astype(float)
    section, name = key.split(".", 1)
    value = spec["set"].get(key, spec["base"].get(section, {}).get(name, default))
    return np.full(len(cols["run"]), np.nan if value is None else float(value))


def _normals(slope: np.ndarray, azimuth: np.ndarray) -> np.ndarray:
    """(N, 3) unit normals of floors ``slope`` (deg) falling towards ``azimuth`` (deg)."""
    return np.array([ground.normal(float(a), float(b)) for a, b in zip(slope, azimuth)])


def section(cols: dict[str, np.ndarray], spec: dict[str, Any]) -> list[str]:
    """HTML parts: the cost of the believed floor, or [] where no run believes a wrong one."""
    n_runs = len(cols["run"])
    laws = (cols["controller.law"] if "controller.law" in cols
            else np.full(n_runs, spec["base"]["controller"].get("law", "paper"), dtype=object))
    takes = {str(law): "n1" in [p.name for p in registry.resolve(str(law)).params] for law in set(laws)}
    believes = np.array([takes[str(law)] for law in laws])
    if not believes.any() or not ({"controller.slope_deg", "controller.slope_azimuth_deg"} & set(cols)):
        return []
    slope = _values(cols, spec, "ground.slope_deg", 0.0)
    azimuth = _values(cols, spec, "ground.slope_azimuth_deg", 0.0)
    b_slope = _values(cols, spec, "controller.slope_deg", None)
    b_azimuth = _values(cols, spec, "controller.slope_azimuth_deg", None)
    b_slope = np.where(np.isfinite(b_slope), b_slope, slope)  # None: the ground's
    b_azimuth = np.where(np.isfinite(b_azimuth), b_azimuth, azimuth)
    n, nb = _normals(slope, azimuth), _normals(b_slope, b_azimuth)
    angle = np.degrees(np.arccos(np.clip(np.sum(n * nb, axis=1), -1.0, 1.0)))
    mu = _values(cols, spec, "contact.friction", 1.0)
    error = cols["final_position_error"].astype(float)
    stopped = cols["diverged"].astype(bool) | (cols["law_failed"].astype(bool) if "law_failed" in cols
                                               else np.zeros(n_runs, bool))
    # the runs that can hold still where they end: a law's offset, not a slide down the slope
    holdable = mu >= np.tan(np.radians(slope))
    use = believes & ~stopped & holdable & np.isfinite(error)
    wrong = use & (angle >= MIN_ANGLE_DEG)
    if not wrong.any():
        return []
    per_degree = error[wrong] / angle[wrong]
    c = float(np.median(per_degree))
    lo, hi = (float(x) for x in np.quantile(per_degree, [0.05, 0.95]))
    edges = [0.0, MIN_ANGLE_DEG, 0.5, 1.0, 2.0, 4.0, 8.0, 180.0]
    rows = []
    holds = cols["position_holds"].astype(bool) if "position_holds" in cols else np.zeros(n_runs, bool)
    for a, b in zip(edges[:-1], edges[1:]):
        m = use & (angle >= a) & (angle < b)
        if m.any():
            rows.append([f"{a:g} – {b:g}°", str(int(m.sum())), f"{np.median(error[m]) * 100:.3g} cm",
                         f"{error[m].max() * 100:.3g} cm", f"{int(holds[m].sum())}/{int(m.sum())}"])
    names = ", ".join(sorted(k for k, v in takes.items() if v))
    sideways = np.degrees(2 * np.arcsin(np.sin(np.radians(5.0)) * np.sin(np.radians(10.0))))
    text = (f"<p>{esc(names)} believes the floor (<code>controller.slope_deg</code>, "
            "<code>controller.slope_azimuth_deg</code>) and feeds gravity's moment forward for it: a "
            "wrong belief leaves that moment's error to its position loop, as an offset at the end. "
            f"Over the {int(wrong.sum())} runs whose believed normal is at least {MIN_ANGLE_DEG:g}° off "
            f"the floor's (of {int(use.sum())} that ran where the ball can hold still, μ ≥ tan α), "
            f"<b>the final position error is {c * 100:.3g} cm per degree</b> between the believed and "
            f"the true normal (the median of error / angle; 90 % of the runs within {lo * 100:.3g} – "
            f"{hi * 100:.3g} cm per degree). On a 5° slope, believing 4° is 1° off; believing the "
            f"downhill direction 20° off is {sideways:.2f}° off; believing level ground is 5° off.</p>")
    return ["<h2>What a wrong belief of the floor costs</h2>", text,
            table(["angle between the believed and the true normal", "runs", "median final position error",
                   "largest", "position holds"], rows)]
