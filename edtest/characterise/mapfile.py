"""The measured map as an efficiency-map CSV, in exactly the format ``eds.efficiency_map_file`` reads.

Format (``edtest/data/eds/README.md``): ``#`` comment lines, the header
``speed_rpm,torque_nm,efficiency`` and a full rectangular grid. The grid's speeds are 0 and the
measured speed lines; its torques are the plan's ``map_torques_nm`` (default: the grid's
absolute torques, or its fractions times the peak motoring / generating torque) and 0. Each
value is the measured field of :func:`edtest.characterise.zone.field_at` (measured points exact,
linear between them, constant beyond the outermost ones); N = 0 repeats the lowest line and
T = 0 the smallest motoring torque, as the shipped map does. The comment lines carry the run's
identity::

    # edtest-characterisation: plan=bus_eds_map plan_sha256=... started_utc=... bench=sim dc_voltage_v=614

which a cycle plan's report cites as the map's provenance (:func:`read_provenance`).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from edtest.characterise.zone import SpeedLines, field_at

PROVENANCE_TAG = "# edtest-characterisation:"
#: Efficiencies written are clipped into the format's (0, 1].
ETA_MIN, ETA_MAX = 1e-3, 1.0


def map_grid(sl: SpeedLines, torques_nm: list[float]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The map's axes and values: (speeds, torques, eta[i, j]) from the measured field."""
    speeds = np.unique(np.concatenate([[0.0], sl.speeds_rpm]))
    have = {q: any(len(t) for t, _ in sl.lines[q]) for q in sl.lines}
    wanted = [t for t in torques_nm if (t > 0 and have["motoring"]) or (t < 0 and have["generating"])]
    torques = np.unique(np.concatenate([[0.0], np.asarray(wanted, dtype=float)]))
    n = np.maximum(speeds, sl.speeds_rpm.min())[:, None]
    eta = np.empty((len(speeds), len(torques)))
    for j, t in enumerate(torques):
        if t < 0:
            eta[:, j] = field_at(sl, "generating", n[:, 0], np.full(len(speeds), t))
        else:  # T = 0: the smallest motoring torque's value (constant beyond the measured ends)
            eta[:, j] = field_at(sl, "motoring", n[:, 0], np.full(len(speeds), max(t, 1e-9)))
    return speeds, torques, np.clip(eta, ETA_MIN, ETA_MAX)


def write_map_csv(path: Path, sl: SpeedLines, torques_nm: list[float],
                  provenance: dict[str, Any], notes: list[str]) -> Path:
    """Write the measured map CSV (under a temporary name, renamed when complete)."""
    speeds, torques, eta = map_grid(sl, torques_nm)
    tag = " ".join(f"{k}={str(v).replace(' ', '_')}" for k, v in provenance.items())
    lines = ["# Efficiency map eta(N, T) measured by an edtest characterisation "
             "(GB/T 18488-style steady-state sweep).",
             f"{PROVENANCE_TAG} {tag}"]
    lines += [f"# {n}" for n in notes]
    lines.append("# eta = shaft/DC power when motoring (T > 0), DC/shaft power when generating.")
    lines.append("speed_rpm,torque_nm,efficiency")
    for i, n in enumerate(speeds):
        for j, t in enumerate(torques):
            lines.append(f"{n:g},{t:.6g},{eta[i, j]:.5f}")
    tmp = path.with_name(path.name + ".part")
    tmp.write_text("\n".join(lines) + "\n", encoding="utf-8")
    os.replace(tmp, path)
    return path


def read_provenance(path: str | Path) -> dict[str, str] | None:
    """The run identity in a map CSV written by a characterisation, or None (any other map)."""
    try:
        with Path(path).open(encoding="utf-8") as handle:
            for line in handle:
                if not line.startswith("#"):
                    return None
                if line.startswith(PROVENANCE_TAG):
                    pairs = line[len(PROVENANCE_TAG):].split()
                    return dict(p.split("=", 1) for p in pairs if "=" in p)
    except OSError:
        return None
    return None


def provenance_text(path: str | Path) -> str:
    """One line for a report: which characterisation run measured this map (``""``: none)."""
    p = read_provenance(path)
    if not p:
        return ""
    return (f"measured by characterisation {p.get('plan', '?')} (plan SHA-256 "
            f"{p.get('plan_sha256', '?')[:16]}…) started {p.get('started_utc', '?')} on bench "
            f"{p.get('bench', '?')} at {p.get('dc_voltage_v', '?')} V")
