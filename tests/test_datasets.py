import importlib.util
import json
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from pinik.apps.datasets import (
    DATASET_NAMES,
    Dataset,
    InvalidDatasetError,
    UnknownDatasetError,
    load_dataset,
)
from pinik.core.errors import PinikError
from pinik.core.resources import scenes_dir

ROOT = Path(__file__).resolve().parent.parent
NAMES = ["I", "II"]
TOL = 1e-9


@pytest.fixture(scope="module", params=NAMES)
def ds(request) -> Dataset:
    return load_dataset(request.param)


def _script():
    script = ROOT / "scripts" / "make_datasets.py"
    spec = importlib.util.spec_from_file_location("make_datasets", script)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize(
    "alias,name",
    [("I", "I"), ("i", "I"), ("1", "I"), ("II", "II"), ("ii", "II"), ("2", "II"), (" Ii ", "II")],
)
def test_names_and_aliases(alias, name):
    assert load_dataset(alias).name == name


def test_load_by_path_equals_by_name():
    for name in NAMES:
        assert load_dataset(scenes_dir() / f"{name}.json") == load_dataset(name)
        assert load_dataset(str(scenes_dir() / f"{name}.json")) == load_dataset(name)


def test_table_area(ds):
    np.testing.assert_allclose(ds.table.center, [0.45, 0.0])
    np.testing.assert_allclose(ds.table.size, [0.4, 0.4])
    assert ds.table.height == 0.0
    assert "stand-in" in ds.description and "Fig. 4" in ds.description


def test_shapes_and_counts(ds):
    assert 4 <= len(ds.places) <= 6
    assert len(ds.trajectories) >= 5
    assert {t.kind for t in ds.trajectories} == {"lift", "push"}
    for t in ds.trajectories:
        assert t.points.shape == (20, 3)
        assert len(t) == 20
        assert np.all(np.isfinite(t.points))
    assert len({t.name for t in ds.trajectories}) == len(ds.trajectories)
    assert len({p.name for p in ds.places}) == len(ds.places)


def test_everything_inside_area_on_table(ds):
    lo, hi = ds.table.lower, ds.table.upper
    np.testing.assert_allclose(hi - lo, [0.4, 0.4])
    for p in ds.places:
        assert ds.table.contains(p.position)
        assert p.position[2] == pytest.approx(ds.rest_height)
    for t in ds.trajectories:
        assert np.all(t.points[:, :2] >= lo - TOL) and np.all(t.points[:, :2] <= hi + TOL)
        assert np.all(t.points[:, 2] >= ds.table.height - TOL)
        assert np.all(ds.table.contains(t.points))
    blo, bhi = ds.bounds
    assert np.all(blo[:2] >= lo - TOL) and np.all(bhi[:2] <= hi + TOL) and blo[2] >= 0.0


def test_start_and_end_at_places(ds):
    for t in ds.trajectories:
        assert t.start != t.end
        np.testing.assert_allclose(t.points[0], ds.place(t.start).position, atol=TOL)
        np.testing.assert_allclose(t.points[-1], ds.place(t.end).position, atol=TOL)


def test_push_is_straight_on_table(ds):
    pushes = ds.trajectories_of("push")
    assert pushes
    for t in pushes:
        np.testing.assert_allclose(t.points[:, 2], ds.table.height + 0.05, atol=TOL)
        a, b = t.points[0], t.points[-1]
        u = (b - a) / np.linalg.norm(b - a)
        rel = t.points - a
        off_line = np.linalg.norm(rel - np.outer(rel @ u, u), axis=1)
        assert off_line.max() < 1e-5
        assert np.all(np.diff(rel @ u) > 0)  # monotone from start to end
        assert t.length == pytest.approx(np.linalg.norm(b - a), abs=1e-5)


def test_lift_is_arc_above_table(ds):
    lifts = ds.trajectories_of("lift")
    assert lifts
    for t in lifts:
        z = t.points[:, 2]
        rest = ds.rest_height
        assert z[0] == pytest.approx(rest) and z[-1] == pytest.approx(rest)
        assert 0.14 <= z.max() - ds.table.height <= 0.26
        middle = z[5:15]
        assert np.all(middle > rest + 0.05)
        peak = int(np.argmax(z))
        assert 7 <= peak <= 12
        assert np.all(np.diff(z[: peak + 1]) >= -TOL) and np.all(np.diff(z[peak:]) <= TOL)
        # the arc stays in the vertical plane through its two places
        a, b = t.points[0, :2], t.points[-1, :2]
        u = (b - a) / np.linalg.norm(b - a)
        rel = t.points[:, :2] - a
        assert np.abs(rel[:, 0] * u[1] - rel[:, 1] * u[0]).max() < 1e-5
        assert t.length > np.linalg.norm(b - a)


def test_spacing(ds):
    for t in ds.trajectories:
        assert t.max_step <= 0.03
        assert t.steps.min() > 0.0
    assert max(t.max_step for t in ds.trajectories_of("push")) <= 0.02


def test_base_placement():
    assert load_dataset("I").base.isApprox(pin.SE3.Identity())
    base = load_dataset("II").base
    np.testing.assert_allclose(base.translation, [0.0, -0.1, 0.0])
    np.testing.assert_allclose(pin.rpy.matrixToRpy(base.rotation), [0.0, 0.0, np.deg2rad(20.0)])
    ds = load_dataset("II")
    p = ds.trajectories[0].points
    np.testing.assert_allclose(np.array([base.act(x) for x in ds.in_base_frame(p)]), p, atol=1e-12)


def test_sets_differ():
    one, two = load_dataset("I"), load_dataset("II")
    assert one != two
    pos1 = {p.name: p.position for p in one.places}
    pos2 = {p.name: p.position for p in two.places}
    assert any(k not in pos1 or not np.allclose(pos1[k], v) for k, v in pos2.items())

    def edge_margin(ds):
        xy = np.array([p.position[:2] for p in ds.places])
        return np.minimum(xy - ds.table.lower, ds.table.upper - xy).min(axis=1).mean()

    assert edge_margin(two) < edge_margin(one)  # set II is nearer the edges: harder


def test_lookups(ds):
    first = ds.trajectories[0]
    assert ds.trajectory(first.name) is first
    assert ds.trajectory(0) is first and ds.trajectory(-1) is ds.trajectories[-1]
    assert ds.place(ds.places[0].name) is ds.places[0]
    with pytest.raises(PinikError, match="places: "):
        ds.place("garage")
    with pytest.raises(PinikError, match="trajectories: "):
        ds.trajectory("nowhere")
    with pytest.raises(PinikError):
        ds.trajectory(len(ds.trajectories))
    with pytest.raises(PinikError):
        ds.trajectories_of("throw")
    with pytest.raises(ValueError):
        first.points[0, 0] = 1.0  # read-only


def test_unknown_name_lists_known():
    with pytest.raises(UnknownDatasetError) as info:
        load_dataset("III")
    assert isinstance(info.value, PinikError)
    for name in DATASET_NAMES:
        assert name in str(info.value)
    assert "'III'" in str(info.value)


def test_malformed_files(tmp_path):
    bad = tmp_path / "broken.json"
    bad.write_text("{not json")
    with pytest.raises(InvalidDatasetError, match="broken.json"):
        load_dataset(bad)
    doc = json.loads((scenes_dir() / "I.json").read_text())
    cases = {
        "shape": lambda d: d["trajectories"][0].__setitem__("points", [[0.0, 1.0]] * 20),
        "kind": lambda d: d["trajectories"][0].__setitem__("kind", "throw"),
        "place": lambda d: d["trajectories"][0].__setitem__("end", "garage"),
        "missing": lambda d: d.pop("places"),
        "nan": lambda d: d["places"][0].__setitem__("position", [0.4, float("nan"), 0.05]),
    }
    for label, mutate in cases.items():
        d = json.loads(json.dumps(doc))
        mutate(d)
        path = tmp_path / f"{label}.json"
        path.write_text(json.dumps(d))
        with pytest.raises(InvalidDatasetError) as info:
            load_dataset(path)
        assert isinstance(info.value, PinikError)
        assert f"{label}.json" in str(info.value)


def test_deterministic_loading():
    for name in NAMES:
        a, b = load_dataset(name), load_dataset(name)
        assert a == b and a is not b


def test_generator_check_passes(capsys):
    assert _script().main(["--check"]) == 0
    assert "differs" not in capsys.readouterr().out


def test_generator_is_deterministic(tmp_path):
    module = _script()
    assert module.main(["--out", str(tmp_path)]) == 0
    for name in NAMES:
        written = (tmp_path / f"{name}.json").read_bytes()
        assert written == (scenes_dir() / f"{name}.json").read_bytes()
    (tmp_path / "II.json").write_text("{}")
    assert module.main(["--check", "--out", str(tmp_path)]) == 1
