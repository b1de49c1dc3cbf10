"""The command line's output: metrics as one JSON object or an aligned table
with units, plain JSON data, and an --out folder checked before any work."""
from __future__ import annotations

import json
import math
import numbers
import os
from pathlib import Path
from typing import Any

__all__ = ["check_output_dir", "format_metrics", "jsonable", "metrics_json"]


def jsonable(obj: Any) -> Any:
    """Plain JSON data: numpy scalars/arrays converted, NaN and inf -> None."""
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if hasattr(obj, "tolist") and not isinstance(obj, (str, bytes)):  # numpy scalars and arrays
        return jsonable(obj.tolist())
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if obj is None or isinstance(obj, (str, bool, int)):
        return obj
    return str(obj)


def metrics_json(metrics: dict, reason: str | None = None) -> str:
    """One JSON object of the metrics (status first, then reason), NaN -> null."""
    ordered: dict[str, Any] = {"status": metrics.get("status")}
    if reason is not None:
        ordered["reason"] = reason
    ordered.update((k, v) for k, v in metrics.items() if k not in ordered)
    return json.dumps(jsonable(ordered), allow_nan=False)


#: Units shown next to the metrics ('%': a fraction, shown in percent).
_UNITS = {
    "t_end": "s",
    "speed": "m/s",
    "cot_positive": "(dimensionless)",
    "cot_absolute": "(dimensionless)",
    "cot_elements": "(dimensionless)",
    "double_support": "%",
    "ground_pull": "%",
    "peak_torque": "N m",
    "step_period": "s",
    "step_length": "m",
    "stride_spread": "(m, rad, m/s, rad/s mixed)",
    "wall_time": "s (wall clock)",
    "inconsistent_time": "s",
}  # the counts (impacts, steps, events, inconsistent_modes) have no unit


def _show(value: Any) -> str:
    if isinstance(value, bool) or value is None:
        return str(value)
    if isinstance(value, numbers.Integral):
        return str(int(value))
    try:
        x = float(value)
    except (TypeError, ValueError):
        return str(value)
    if math.isnan(x):
        return "n/a"
    return f"{x:.4g}"


def format_metrics(metrics: dict, reason: str = "") -> str:
    """An aligned two-column table of the metrics, status (and reason) first,
    each number with its unit (fractions in percent)."""
    status = str(metrics.get("status", "?"))
    reason = reason or str(metrics.get("reason") or "")
    rows = [("status", f"{status} ({reason})" if reason else status)]
    for key, value in metrics.items():
        if key in ("status", "reason"):
            continue
        unit = _UNITS.get(key)
        if unit == "%" and isinstance(value, numbers.Real) and not isinstance(value, bool):
            value, unit = 100.0 * float(value), "%"
        text = _show(value)
        rows.append((key, f"{text} {unit}" if unit and text != "n/a" else text))
    width = max(len(k) for k, _ in rows)
    return "\n".join(f"{k:<{width}}  {v}" for k, v in rows)


def check_output_dir(path: str | os.PathLike) -> Path:
    """`--out` checked before any work (`walktune.config.atomic.check_output_dir`;
    imported here, not at the top: walktune.config loads PyYAML, and `--help` stays light)."""
    # imported here, not at the top: `walktune --help` imports every cli module (start-up speed)
    from walktune.config.atomic import check_output_dir as check

    return check(path, option="--out")
