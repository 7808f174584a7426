"""Grasp-quality maps: counts, files (PNG, CSV, JSON), the `adagrasp map` command."""

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest

from adagrasp_drake import cli, objects

from adagrasp_drake.grasp import maps
from adagrasp_drake.grasp.planning import planned_grasp

SPHERE = "sphere_d72"
BOX = "cuboid_40x60x200"
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def sphere_maps():
    obj = objects.get(SPHERE)
    plan = planned_grasp(SPHERE)
    return (maps.quality_map(obj, plan), maps.quality_map(obj, plan, compensated=True))


def test_a_default_map_has_289_squares_with_counts_in_range(sphere_maps):
    for quality in sphere_maps:
        assert quality.squares == 289 and len(quality.offsets) == 17
        assert quality.offsets[0] == pytest.approx(-0.040)
        assert quality.offsets[-1] == pytest.approx(0.040)
        counts = [quality.count(r) for r in ("out", "grasp", "fc")]
        assert sum(counts) == 289 and all(0 <= c <= 289 for c in counts)
        # exact: the centres are k * step, and k = 0 gives 0.0
        centre = int(np.flatnonzero((quality.dx == 0) & (quality.dy == 0))[0])
        assert quality.regions[centre] == "fc"  # zero error reproduces the plan


def test_compensation_keeps_at_least_the_direct_force_closure_region_of_the_sphere(sphere_maps):
    direct, compensated = sphere_maps
    assert compensated.reg_fc >= direct.reg_fc >= 1


def test_the_fc_hull_encloses_exactly_the_fc_squares_or_is_none(sphere_maps):
    for quality in sphere_maps:
        hull = quality.hull
        fc = np.column_stack([quality.dx, quality.dy])[quality.fc_mask]
        if hull is None:
            assert len(fc) < 3 or np.linalg.matrix_rank(fc - fc[0]) < 2
            continue
        assert len(hull.points) == quality.reg_fc
        # every fc square lies inside (or on) the hull
        assert np.all(hull.equations[:, :2] @ fc.T + hull.equations[:, 2:3] <= 1e-12)


def test_mean_dq_averages_the_rated_squares_outside_reg_out(sphere_maps):
    for quality in sphere_maps:
        rated = np.array([r != "out" for r in quality.regions]) & np.isfinite(quality.dq)
        assert quality.mean_dq == pytest.approx(np.mean(quality.dq[rated]))


def _read_files(out_dir: Path, name: str):
    with open(out_dir / f"{name}_maps.csv", newline="") as stream:
        rows = list(csv.DictReader(stream))
    document = json.loads((out_dir / f"{name}_maps.json").read_text())
    return rows, document


def test_written_maps_are_valid_png_and_csv_and_json_with_equal_numbers(tmp_path):
    obj = objects.get(SPHERE)
    paths = maps.write_maps(obj, tmp_path / "maps")
    names = sorted(p.name for p in paths)
    assert names == sorted([f"{SPHERE}_direct.png", f"{SPHERE}_compensated.png",
                            f"{SPHERE}_maps.csv", f"{SPHERE}_maps.json"])
    for path in paths:
        assert path.is_file()
        if path.suffix == ".png":
            data = path.read_bytes()
            assert data.startswith(PNG_SIGNATURE) and len(data) > 5000
    assert not [p for p in (tmp_path / "maps").iterdir() if p.name.startswith(".")]
    rows, document = _read_files(tmp_path / "maps", SPHERE)
    assert len(rows) == len(document["rows"]) == 2 * 289
    # exact: both files write the same floats as Python's shortest round-trip repr
    for row, entry in zip(rows, document["rows"]):
        for column in ("dx_mm", "dy_mm", "dtheta_deg"):
            assert float(row[column]) == entry[column]
        assert row["mode"] == entry["mode"] and row["region"] == entry["region"]
        assert (row["dq"] == "") == (entry["dq"] is None)
        if entry["dq"] is not None:
            assert float(row["dq"]) == entry["dq"]
    summary = {s["mode"]: s for s in document["summary"]}
    fc = {mode: sum(r["region"] == "fc" and r["mode"] == mode for r in rows) for mode in summary}
    assert {mode: s["reg_fc"] for mode, s in summary.items()} == fc
    assert document["plan_dq"] == pytest.approx(planned_grasp(SPHERE).dq)


def test_a_non_rotating_body_gets_an_angle_sweep_over_its_symmetry_range(tmp_path):
    obj = objects.get(BOX)
    sweep = maps.angle_sweep(obj, step_deg=45.0, range_m=0.010, step_m=0.005)
    # exact: integer multiples of the 45° step, rounded to 1e-9° by angle_sweep; the CSV's
    # angles are rounded to 1e-6° (maps._deg)
    np.testing.assert_array_equal(sweep.dtheta_deg, [-90.0, -45.0, 0.0, 45.0, 90.0])
    assert all(m.squares == 25 for m in sweep.direct + sweep.compensated)
    assert sweep.counts("direct")[2] >= 1  # zero error is force closure
    paths = maps.write_maps(obj, tmp_path, range_m=0.010, step_m=0.005, theta_step_deg=45.0)
    assert (tmp_path / f"{BOX}_angle_sweep.png").read_bytes().startswith(PNG_SIGNATURE)
    rows, document = _read_files(tmp_path, BOX)
    assert len(paths) == 5 and len(rows) == 2 * 5 * 25
    assert sorted({float(r["dtheta_deg"]) for r in rows}) == [-90.0, -45.0, 0.0, 45.0, 90.0]
    with pytest.raises(ValueError, match="rotating"):
        maps.angle_sweep(objects.get(SPHERE))


@pytest.mark.parametrize("kwargs, field", [
    (dict(range_m=0.060), "range_m"),
    (dict(range_m=math.nan), "range_m"),
    (dict(step_m=0.0), "step_m"),
    (dict(step_m=0.0001), "step_m"),
    (dict(dtheta=0.1), "dtheta"),
])
def test_bad_map_arguments_are_refused_with_the_field_named(kwargs, field):
    with pytest.raises(ValueError, match=field):
        maps.quality_map(objects.get(SPHERE), **kwargs)


def test_map_command_writes_the_files(tmp_path, capsys):
    out = tmp_path / "new" / "maps"
    assert cli.main(["map", "--object", SPHERE, "--out", str(out), "--range-mm", "20"]) == 0
    assert sorted(p.name for p in out.iterdir()) == sorted(
        [f"{SPHERE}_direct.png", f"{SPHERE}_compensated.png", f"{SPHERE}_maps.csv",
         f"{SPHERE}_maps.json"])
    rows, _ = _read_files(out, SPHERE)
    assert len(rows) == 2 * 81
    assert "wrote 4 files" in capsys.readouterr().out


@pytest.mark.parametrize("argv, field", [
    (["--object", "teapot"], "object"),
    (["--object", SPHERE, "--step-mm", "0"], "--step-mm"),
    (["--object", SPHERE, "--step-mm", "-5"], "--step-mm"),
    (["--object", SPHERE, "--range-mm", "60"], "--range-mm"),
    (["--object", SPHERE, "--range-mm", "nan"], "--range-mm"),
    (["--object", SPHERE, "--theta-step-deg", "nan"], "--theta-step-deg"),
])
def test_bad_map_input_exits_2_naming_the_field_and_writes_nothing(tmp_path, capsys, argv, field):
    out = tmp_path / "maps"
    assert cli.main(["map", *argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("adagrasp: error: ") and field in err
    assert not out.exists() and list(tmp_path.iterdir()) == []
