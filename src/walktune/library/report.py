"""The library as a table (`walktune library --report`): every exported entry
with its measured figures, and for each speed without one what the last
build found (trials, feasible trials, the candidates' check results)."""
from __future__ import annotations

from typing import Any

from walktune.library.build import entry_path, load_status
from walktune.library.entry import load_entry
from walktune.library.spec import LibrarySpec

__all__ = ["format_report", "library_rows"]

_COLUMNS = ("speed", "cot_positive", "cot_elements", "floquet_max", "push fwd N", "push bwd N", "model error",
            "pushes", "worst torque N m", "double support")


def library_rows(lib: LibrarySpec) -> list[dict[str, Any]]:
    """One row per exported entry, in speed order: the entry's target speed
    and its header figures (the 'library' provenance; a gain file in OUT_DIR
    that the library did not build, e.g. a study's export, has none: its
    figures are None and `foreign` True), with cot_total, mfpt and
    mfpt_lower95 when the entry has them (a robot profile, the MFPT check)."""
    rows = []
    for speed in sorted(lib.speeds):
        path = entry_path(lib, speed)
        if not path.is_file():
            continue
        _, meta = load_entry(path)
        f = dict.fromkeys(("speed", "cot_positive", "cot_elements", "floquet_max", "push_forward",
                           "push_backward", "peak_torque", "double_support"), None)
        f.update(meta.get("figures") or {})
        checks = {c["name"]: c["figures"] for c in meta.get("checks", [])}
        me, pu = checks.get("model_error", {}), checks.get("pushes", {})
        rows.append({
            "target": speed, "file": str(path), "speed": f["speed"], "cot_positive": f["cot_positive"],
            "cot_elements": f["cot_elements"], "floquet_max": f["floquet_max"], "push_forward": f["push_forward"],
            "push_backward": f["push_backward"], "model_error": f"{me.get('walked', '?')}/{me.get('draws', '?')}",
            "pushes": f"{pu.get('recovered', '?')}/{pu.get('total', '?')}", "peak_torque": f["peak_torque"],
            "double_support": f["double_support"], "cot_total": f.get("cot_total"), "mfpt": f.get("mfpt"),
            "mfpt_lower95": f.get("mfpt_lower95"), "foreign": "figures" not in meta,
        })
    return rows


def _n(x: Any, d: int = 3) -> str:
    return "-" if x is None else f"{x:.{d}f}" if isinstance(x, float) else str(x)


def format_report(lib: LibrarySpec) -> str:
    """The table of entries, then one line per speed without an entry."""
    rows = library_rows(lib)
    world = "" if lib.robot is None else f" on robot {lib.robot.name}"
    lines = [(f"speed library {lib.name} ({lib.actuation}{world}; entries in {lib.out_dir}): {sum(not r['foreign'] for r in rows)} of"
             f" {len(lib.speeds)} speeds verified")]
    extra = (("cot_total",) if lib.robot is not None else ()) + (("MFPT lb95",) if lib.mfpt is not None else ())
    if rows:
        lines.append("  ".join(f"{c:>12}" for c in _COLUMNS + extra))
        for r in rows:
            cells: tuple[str, ...] = (
                f"{r['target']:.2f} ({_n(r['speed'])})", _n(r["cot_positive"]), _n(r["cot_elements"]),
                _n(r["floquet_max"]), _n(r["push_forward"], 0), _n(r["push_backward"], 0), r["model_error"],
                r["pushes"], _n(r["peak_torque"], 1), _n(r["double_support"]))
            cells += ((_n(r["cot_total"]),) if lib.robot is not None else ()) + (
                (_n(r["mfpt_lower95"], 0),) if lib.mfpt is not None else ())
            lines.append("  ".join(f"{c:>12}" for c in cells))
        for r in rows:
            if r["foreign"]:
                lines.append(f"{r['target']:.2f} m/s: {r['file']} was not built by the library (no measured figures,"
                             " not verified by its checks): kept as it is, and its neighbours start from it")
    status = load_status(lib)
    for speed in lib.speeds:
        if entry_path(lib, speed).is_file():
            continue
        st = status.get(speed)
        if st is None:
            lines.append(f"{speed:.2f} m/s: not built yet")
            continue
        lines.append(f"{speed:.2f} m/s: {st['status']} ({st['trials']} trials, {st['feasible']} feasible,"
                     f" warm start: {st['warm_from']})")
        for c in st["candidates"]:
            summary = "; ".join(f"{k['name']}: {k['summary']}" for k in c["checks"])
            lines.append(f"    trial #{c['trial']} (cot {c['cot']:.4f}): {summary}")
    return "\n".join(lines)
