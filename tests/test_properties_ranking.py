"""Designs that tie on every earlier key are ranked by manipulability, then joint margin.

The documented ranking (:data:`pinik.analysis.report.RANKING_TEXT`): every target
reached first, then more targets reached, then the worst target's solution
count, then the *larger* median manipulability, then the *larger* smallest
joint margin. Reports are built with chosen measures so that exactly one key
decides; and :func:`pinik.compare_designs` is run on one arm at two bases whose
targets it reaches equally well but with a manipulability known in closed form.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from helpers import PLANAR_L1, PLANAR_L2, planar_urdf

import pinik
from pinik.analysis.report import RANKING_TEXT, DesignReport


def _report(name, manipulability, margin, reached=(True, True, True), solutions=2):
    """A report on three targets with the given per-target measures (NaN where not reached)."""
    reachable = np.array(reached)
    n = len(reachable)
    return DesignReport(
        name=name,
        base=pin.SE3.Identity(),
        positions=np.zeros((n, 3)),
        reachable=reachable,
        solutions=np.where(reachable, solutions, 0),
        manipulability=np.where(reachable, manipulability, np.nan),
        joint_margin=np.where(reachable, margin, np.nan),
        position_error=np.zeros(n),
        q=np.zeros((n, 2)),
    )


def _ranking(*reports):
    return [r.name for r in sorted(reports, key=DesignReport.order_key)]


def test_the_ranking_text_names_manipulability_before_the_joint_margin():
    assert RANKING_TEXT.index("manipulability") < RANKING_TEXT.index("joint margin")


@pytest.mark.parametrize("order", [(0, 1, 2), (2, 1, 0), (1, 2, 0)])
def test_a_larger_median_manipulability_ranks_first_when_all_else_ties(order):
    reports = [
        _report("high", [0.1, 0.30, 0.9], [0.5, 0.5, 0.5]),  # median 0.30
        _report("mid", [0.2, 0.25, 0.2], [0.9, 0.9, 0.9]),  # median 0.20 (better margin)
        _report("low", [0.05, 0.1, 0.9], [1.0, 1.0, 1.0]),  # median 0.10 (best margin)
    ]
    assert _ranking(*(reports[i] for i in order)) == ["high", "mid", "low"]


@pytest.mark.parametrize("order", [(0, 1, 2), (2, 1, 0), (1, 0, 2)])
def test_a_larger_smallest_joint_margin_ranks_first_when_manipulability_ties(order):
    manip = [0.2, 0.3, 0.4]
    reports = [
        _report("wide", manip, [0.8, 0.6, 0.7]),  # smallest 0.6
        _report("middle", manip, [0.4, 2.0, 2.0]),  # smallest 0.4 (a larger mean)
        _report("tight", manip, [0.1, 3.0, 3.0]),  # smallest 0.1
    ]
    assert _ranking(*(reports[i] for i in order)) == ["wide", "middle", "tight"]


def test_the_earlier_keys_decide_before_manipulability():
    best_measures = ([0.9, 0.9, 0.9], [1.0, 1.0, 1.0])
    fewer = _report("fewer solutions", *best_measures, solutions=1)
    missed = _report("one missed", *best_measures, reached=(True, True, False))
    plain = _report("plain", [0.1, 0.1, 0.1], [0.1, 0.1, 0.1])
    assert _ranking(missed, fewer, plain) == ["plain", "fewer solutions", "one missed"]


def test_compare_designs_ranks_the_base_of_larger_manipulability_first():
    # one planar 2R arm, targets on a small ring at 0.55 m from one base and 0.35 m from
    # the other: both reach all with both elbows, and l1 l2 |sin θ2| (the law of cosines
    # gives θ2 from the distance) is about 0.15 from the first base, 0.10 from the second
    arm = pinik.load_robot(planar_urdf())
    angles = np.linspace(0, 2 * np.pi, 6, endpoint=False)
    points = 0.03 * np.c_[np.cos(angles), np.sin(angles), np.zeros(6)]
    bases = {
        "near": pin.SE3(np.eye(3), np.array([-0.35, 0.0, 0.0])),
        "far": pin.SE3(np.eye(3), np.array([0.0, -0.55, 0.0])),
    }
    comparison = pinik.compare_designs(
        {"near": arm, "far": arm}, points, bases=bases, workers=1, progress=False
    )
    near, far = comparison.reports["near"], comparison.reports["far"]
    for report in (near, far):
        assert report.all_reached and report.worst_solutions == 2
    for report, base in ((near, bases["near"]), (far, bases["far"])):
        r = np.linalg.norm(points - base.translation, axis=1)
        cos2 = (r**2 - PLANAR_L1**2 - PLANAR_L2**2) / (2 * PLANAR_L1 * PLANAR_L2)
        expected = PLANAR_L1 * PLANAR_L2 * np.sqrt(1 - cos2**2)
        assert np.allclose(report.manipulability, expected, atol=1e-6)
    assert far.median_manipulability > near.median_manipulability + 0.03
    assert comparison.ranking == ("far", "near")
