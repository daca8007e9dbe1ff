"""Generate models/scenes/I.json and II.json, stand-ins for the paper's two data sets.

The paper (§IV-A, Fig. 4) transports objects between "characteristic places" inside
an area of about 40 cm x 40 cm; lifted objects follow arcs (red in Fig. 4), pushed
objects slide straight over the table (green). The original human-demonstration data
are not public, so these scenes are deterministic stand-ins built from fixed numbers:

- world frame z up, table top at z = 0, the 40 cm x 40 cm area centred at
  (0.45, 0.0) m for both sets;
- a place is where a 10 cm tall object rests: its centre, at z = 0.05 m;
- "push": a straight line between two places at z = 0.05 m, 20 evenly spaced points;
- "lift": a half ellipse in the vertical plane through both places (straight up,
  over, straight down) whose apex is 0.15-0.25 m above the table, sampled at 20
  points evenly spaced along the arc;
- set I: five places well inside the area, robot base at the world origin;
- set II: six places near the edges of the area (longer, harder paths), robot base
  at (0.0, -0.1, 0.0) m and turned by 20 deg about z.

Every trajectory has exactly 20 points, starts on its start place and ends on its end
place; consecutive points are at most 3 cm apart. Coordinates are rounded to 1 um.

Usage:
    python scripts/make_datasets.py            # write models/scenes/I.json and II.json
    python scripts/make_datasets.py --check    # exit 1 if a shipped file differs
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path

import numpy as np

from pinik.model import urdfgen

OUT = Path(__file__).resolve().parent.parent / "models" / "scenes"
N_POINTS = 20
TABLE = {"center": [0.45, 0.0], "size": [0.4, 0.4], "height": 0.0}
OBJECT_HEIGHT = 0.1
REST_Z = TABLE["height"] + OBJECT_HEIGHT / 2
MAX_STEP = 0.03
DECIMALS = 6

# name -> (places {name: (x, y)}, trajectories [(kind, start, end, apex z or None)], base)
SETS = {
    "I": {
        "summary": "Five places well inside the area, robot base at the world origin",
        "places": {
            "shelf": (0.33, 0.12),
            "stove": (0.56, 0.11),
            "sink": (0.57, -0.10),
            "table": (0.35, -0.11),
            "counter": (0.46, 0.01),
        },
        "trajectories": [
            ("lift", "shelf", "stove", 0.20),
            ("lift", "stove", "sink", 0.18),
            ("lift", "sink", "table", 0.20),
            ("lift", "table", "shelf", 0.16),
            ("push", "counter", "stove", None),
            ("push", "sink", "counter", None),
            ("push", "table", "counter", None),
        ],
        "base": {"position": [0.0, 0.0, 0.0], "rpy": [0.0, 0.0, 0.0]},
    },
    "II": {
        "summary": "Six places near the edges of the area, robot base shifted and turned by 20 deg",
        "places": {
            "shelf": (0.27, 0.175),
            "stove": (0.63, 0.165),
            "sink": (0.635, -0.175),
            "table": (0.275, -0.165),
            "dishwasher": (0.45, -0.185),
            "tray": (0.47, 0.06),
        },
        "trajectories": [
            ("lift", "shelf", "stove", 0.15),
            ("lift", "stove", "sink", 0.16),
            ("lift", "sink", "table", 0.15),
            ("lift", "table", "shelf", 0.18),
            ("lift", "dishwasher", "shelf", 0.15),
            ("push", "tray", "stove", None),
            ("push", "dishwasher", "sink", None),
            ("push", "table", "dishwasher", None),
            ("push", "tray", "table", None),
        ],
        "base": {"position": [0.0, -0.1, 0.0], "rpy": [0.0, 0.0, float(np.deg2rad(20.0))]},
    },
}


def push_path(start: np.ndarray, end: np.ndarray) -> np.ndarray:
    """A straight line from start to end, N_POINTS evenly spaced points [m]."""
    s = np.linspace(0.0, 1.0, N_POINTS)[:, None]
    return (1.0 - s) * start + s * end


def lift_path(start: np.ndarray, end: np.ndarray, apex_z: float) -> np.ndarray:
    """A half ellipse from start up to apex_z [m] and down to end, even arc-length spacing."""
    phi = np.linspace(0.0, np.pi, 20001)
    mid, half = (start + end) / 2, (end - start) / 2
    rise = apex_z - start[2]
    dense = mid - np.cos(phi)[:, None] * half + np.sin(phi)[:, None] * np.array([0.0, 0.0, rise])
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(dense, axis=0), axis=1))])
    phi_even = np.interp(np.linspace(0.0, arc[-1], N_POINTS), arc, phi)
    return (
        mid
        - np.cos(phi_even)[:, None] * half
        + np.sin(phi_even)[:, None] * np.array([0.0, 0.0, rise])
    )


def build(name: str) -> dict:
    """The JSON document of one data set."""
    spec = SETS[name]
    places = {p: np.array([x, y, REST_Z]) for p, (x, y) in spec["places"].items()}
    trajectories = []
    for kind, start, end, apex in spec["trajectories"]:
        a, b = places[start], places[end]
        pts = push_path(a, b) if kind == "push" else lift_path(a, b, apex)
        pts = np.round(pts, DECIMALS)
        pts[0], pts[-1] = a, b
        step = np.linalg.norm(np.diff(pts, axis=0), axis=1).max()
        assert step <= MAX_STEP, f"{name} {start}->{end}: step {step:.4f} m > {MAX_STEP} m"
        trajectories.append(
            {
                "name": f"{start}_to_{end}",
                "kind": kind,
                "start": start,
                "end": end,
                "points": [[float(v) + 0.0 for v in p] for p in pts],
            }
        )
    description = (
        f"Data set {name} of the paper's experiments (Fig. 4): a deterministic stand-in for "
        "the human manipulation data, which are not public, generated by "
        f"scripts/make_datasets.py (do not edit by hand). {spec['summary']}. Units: m and "
        "rad; world frame z up, table top at z = 0; place positions and trajectory points "
        "are object centres (a 10 cm tall object rests at z = 0.05 m). 'lift' trajectories "
        "are arcs through the air, 'push' trajectories slide straight over the table; each "
        f"has {N_POINTS} points from its start place to its end place."
    )
    return {
        "name": name,
        "description": description,
        "units": {"length": "m", "angle": "rad"},
        "table": TABLE,
        "object": {"height": OBJECT_HEIGHT},
        "base": spec["base"],
        "places": [{"name": p, "position": [float(v) for v in xyz]} for p, xyz in places.items()],
        "trajectories": trajectories,
    }


def to_text(doc: dict) -> str:
    """JSON with two-space indentation and every list of numbers on one line."""
    text = json.dumps(doc, indent=2, ensure_ascii=False)
    flat = re.compile(r"\[\s*([-+0-9.eE,\s]+?)\s*\]")

    def one_line(match: re.Match[str]) -> str:
        return "[" + ", ".join(v.strip() for v in match.group(1).split(",")) + "]"

    return flat.sub(one_line, text) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="compare with the shipped files")
    parser.add_argument("--out", type=Path, default=OUT, help="folder (default: models/scenes/)")
    args = parser.parse_args(argv)
    files = {args.out / f"{name}.json": to_text(build(name)) for name in SETS}
    return urdfgen.sync_generated(files, args.check)


if __name__ == "__main__":
    sys.exit(main())
