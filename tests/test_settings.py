"""Settings and presets: the paper's parameters, validation, overrides, the search's defaults."""

import math
from dataclasses import fields

import pytest

import pinik
from pinik.core.kinds import OrientationMetric
from pinik.ik.options import search_options
from pinik.ik.settings import PRESETS, Settings, resolve_settings
from pinik.search.minimize import SearchOptions

SHARED = ("distinct", "max_rounds", "max_local", "samples_per_round", "keep_fraction", "sigma")


def test_paper_preset_holds_the_papers_parameters():
    # §IV-A in SI units: t = 20 mm, γ = 1/3, α = 300 mm/rad, u = 0.2 rad, 2.5·t, 200 rounds
    paper = PRESETS["paper"]
    assert paper.tolerance == 0.02
    assert paper.gamma == pytest.approx(1 / 3) and paper.alpha == 0.3 and paper.distinct == 0.2
    assert paper.stop_factor == 2.5 and paper.max_rounds == 200
    assert paper.metric is OrientationMetric.EULER_ZYX
    assert paper.orientation_tolerance == pytest.approx(0.02 / 0.3)  # t / α: the same cost
    precise = PRESETS["precise"]
    assert precise == Settings() and precise.tolerance == precise.orientation_tolerance == 1e-6
    assert precise.metric is OrientationMetric.GEODESIC and precise.stop_factor is None


def test_the_search_defaults_have_one_home():
    search = SearchOptions()
    for name in SHARED:
        assert getattr(Settings(), name) == getattr(search, name), name
    options = search_options(Settings())
    for name in SHARED:
        assert getattr(options, name) == getattr(Settings(), name), name


def test_search_options_carry_the_paper_stop_rule():
    options = search_options(PRESETS["paper"])
    assert options.stop_value == pytest.approx(2.5 * 0.02)
    assert search_options(PRESETS["precise"]).stop_value is None
    assert search_options(PRESETS["paper"], first_only=True).first_only


@pytest.mark.parametrize(
    "changes, message",
    [
        ({"tolerance": -1e-3}, "tolerance"),
        ({"tolerance": math.nan}, "tolerance"),
        ({"tolerance": True}, "tolerance"),
        ({"orientation_tolerance": "1e-3"}, "orientation_tolerance"),
        ({"gamma": -0.1}, "gamma"),
        ({"sigma": 0.0}, "sigma"),
        ({"keep_fraction": 1.5}, "keep_fraction"),
        ({"max_rounds": 0}, "max_rounds"),
        ({"max_local": 2.5}, "max_local"),
        ({"metric": "quaternion"}, "metric"),
        ({"metric": 3}, "metric"),
    ],
)
def test_bad_values_are_refused_by_name(changes, message):
    with pytest.raises(pinik.InvalidArgumentError, match=message):
        Settings(**changes)


def test_metric_by_name_and_local_tolerances():
    s = Settings(metric="euler_zyx", tolerance=0.02, orientation_tolerance=0.05, convergence=1e-6)
    assert s.metric is OrientationMetric.EULER_ZYX
    assert s.local_tolerances == (1e-6, 1e-6)  # converge tightly, report at the tolerance
    loose = Settings(tolerance=0.02, orientation_tolerance=0.05)
    assert loose.local_tolerances == (0.02, 0.05)


def test_with_changes_fields_and_refuses_unknown_names():
    s = Settings().with_(tolerance=1e-4, max_rounds=10)
    assert (s.tolerance, s.max_rounds) == (1e-4, 10)
    assert Settings().tolerance == 1e-6  # the original is unchanged (frozen)
    with pytest.raises(pinik.InvalidArgumentError, match="tolerence") as err:
        Settings().with_(tolerence=1e-3)
    assert "tolerance" in str(err.value)  # the message lists the real names
    assert {f.name for f in fields(Settings)} >= set(SHARED)


def test_resolve_settings_presets_and_overrides():
    assert resolve_settings() is PRESETS["precise"]
    assert resolve_settings("paper") is PRESETS["paper"]
    assert resolve_settings("paper", tolerance=None) is PRESETS["paper"]  # None: not given
    custom = Settings(alpha=0.5)
    assert resolve_settings(custom) is custom
    a = resolve_settings("paper", distinct=0.5)
    assert a.distinct == 0.5 and a.tolerance == 0.02
    assert resolve_settings("paper", distinct=0.5) is a  # cached
    # equal numbers of other types are other settings: 1 (an int) must not return True's entry
    assert resolve_settings(max_rounds=1).max_rounds == 1
    with pytest.raises(pinik.InvalidArgumentError, match="presets are"):
        resolve_settings("fastest")
    with pytest.raises(pinik.InvalidArgumentError, match="max_rounds"):
        resolve_settings(max_rounds=True)
