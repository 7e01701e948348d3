"""Range-dependent tracks (datagen.physics.track): the adiabatic field, its node rule, its YAML and
its bad input; checked against today's range-independent field and pykrak's coupled modes."""
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

import physics_checks as pc  # pytest puts tests/ on sys.path: no __init__.py here
from datagen.common.errors import ConfigError
from datagen.physics import field
from datagen.physics.environment import BASELINE
from datagen.physics.track import Track, interpolate, load_environment, solve_track, track_pressure

ROOT = Path(__file__).resolve().parent.parent
wedge = pc.wedge


def test_a_range_independent_track_is_todays_field():
    for nodes in ((0.0,), (0.0, 3000.0, 3100.0, 15000.0)):
        assert pc.uniform_track_difference(nodes) < pc.UNIFORM_TRACK_RTOL


def test_the_field_is_the_adiabatic_sum_written_out():
    """One point by hand: K_m = trapezoids of k_m over the nodes, the shapes linear between nodes."""
    assert pc.hand_written_difference() < pc.HAND_WRITTEN_RTOL


def test_a_mode_cut_off_on_the_path_carries_nothing_past_it():
    """A shallow node in the middle (fewer trapped modes): past it the field is the sum over the
    modes trapped everywhere on the path; before it, over those of the receiver's end."""
    shallow = BASELINE.replace(water_depth_m=30.0)
    tr = Track((0.0, 5000.0, 5100.0, 20000.0), (BASELINE, BASELINE, shallow, shallow))
    tm = solve_track(tr, [100.0])
    deep, few = int(tm.modes[0].count[0]), int(tm.modes[2].count[0])
    assert few < deep
    np.testing.assert_array_equal(tm.path_count[:, 0], [deep, deep, few, few])
    before = track_pressure(tm, None, [10.0], [4000.0])[0, 0, 0]
    np.testing.assert_allclose(before, field.pressure(BASELINE, [100.0], [10.0], [4000.0])[0, 0, 0], rtol=1e-5)


def test_nodes_converge_and_refined_meets_the_stated_rule():
    """The rule (MAX_RANGE_STEP_M, MAX_DEPTH_STEP_M, MAX_RELATIVE_STEP) against nodes 4x as dense,
    on a 5 m rise over 2 km (steeper than the paper's 68-73 m over the track)."""
    r = pc.node_rule()
    assert r["max_depth_step_m"] <= 0.25 + 1e-12 and r["max_range_step_m_on_the_slope"] <= 100.0
    assert r["nodes"] < 40  # the flat far part stays one segment
    assert r["relative_difference"] < pc.NODE_RULE_RTOL and r["p99_abs_dtl_db"] < pc.NODE_RULE_P99_DB


def test_interpolate_is_linear_in_every_parameter_and_the_ssp():
    a = BASELINE.replace(ssp=((0.0, 1500.0), (70.0, 1480.0)))
    b = BASELINE.replace(water_depth_m=72.0, sediment_speed_m_s=1580.0, ssp=((0.0, 1490.0), (20.0, 1490.0), (72.0, 1470.0)))
    m = interpolate(a, b, 0.25)
    assert m.water_depth_m == pytest.approx(70.5) and m.sediment_speed_m_s == pytest.approx(1610.0)
    for z in (0.0, 20.0, 50.0):
        assert m.water_speed_m_s(z) == pytest.approx(0.75 * a.water_speed_m_s(z) + 0.25 * b.water_speed_m_s(z))


def test_pykrak_coupled_modes_agree_on_a_gentle_slope():
    """68 to 73 m over 10 km, the paper's water depths along its track: adiabatic against pykrak's
    one-way coupled modes (its own mode solver, stair steps every 100 m, pressure and radial
    velocity matched). Tolerance: correlation >= 0.9995 and <= 2.5 % difference after one complex
    factor (the codes' sign conventions), median |TL difference| <= 0.3 dB. Where they part
    (slopes of 0.5-2.3 degrees): bench/track_oracle.py and docs/concepts/physics.md."""
    pytest.importorskip("pykrak", reason="pykrak (the GPL-3 test oracle) is not importable")
    import pykrak_oracle as po
    nodes = np.arange(0.0, 10001.0, 100.0)
    envs = [BASELINE.replace(water_depth_m=68.0 + 5.0 * x / 1e4) for x in nodes]
    zs, r = np.array([10.0, 30.0, 50.0]), np.arange(1000.0, 10001.0, 50.0)
    for f in (100.0, 200.0):
        a = pc.field_agreement(track_pressure(Track(tuple(nodes), tuple(envs)), [f], zs, r)[..., 0],
                               po.coupled_field(envs, nodes, f, envs[0].receiver_depth_m, zs, r))
        corr, rel, tl = a["correlation"], a["relative_difference"], a["median_abs_dtl_db"]
        print(f"\n{f:g} Hz: correlation {corr:.6f}, relative difference {rel:.4f}, median |dTL| {tl:.3f} dB")
        assert corr >= 0.9995 and rel <= 0.025 and tl <= 0.3


def track_yaml(tmp_path, d, name="track.yaml"):
    p = tmp_path / name
    p.write_text(yaml.safe_dump(d, sort_keys=False))
    return p


def env_keys(**water):
    d = BASELINE.to_dict()
    d["water"].update(water)
    return {k: d[k] for k in ("water", "sediment", "basement")}


def test_both_yaml_forms_read_the_same_track(tmp_path):
    bathy = track_yaml(tmp_path, {**env_keys(), "receiver_height": 0.2, "bathymetry": [[0.0, 70.0], [5.0, 68.5]]}, "b.yaml")
    nodes = track_yaml(tmp_path, {"receiver_height": 0.2, "nodes": [
        {"range_km": 0.0, **env_keys(depth=70.0)}, {"range_km": 5.0, **env_keys(depth=68.5)}]}, "n.yaml")
    a, b = load_environment(bathy).waveguide, load_environment(nodes).waveguide
    assert isinstance(a, Track) and a == b and a.ranges_m == (0.0, 5000.0) and a.envs[1].water_depth_m == 68.5
    assert load_environment(track_yaml(tmp_path, BASELINE.to_dict(), "e.yaml")).waveguide == BASELINE


def cli(*args):
    return subprocess.run([sys.executable, "-m", "datagen", *map(str, args)], cwd=ROOT, capture_output=True, text=True)


def test_field_of_a_track_file_is_the_adiabatic_field(tmp_path):
    env = track_yaml(tmp_path, {**env_keys(), "receiver_height": 0.2, "bathymetry": [[0.0, 70.0], [8.0, 68.0]]})
    out = tmp_path / "p.npy"
    r = cli("field", "--env", env, "--out", out, "--freqs", "120:130:5", "--depths", "10:20:10", "--ranges-km", "5:9:2")
    assert r.returncode == 0, r.stderr
    assert "refined to" in r.stdout
    ref = track_pressure(load_environment(env).waveguide.refined(), [120.0, 125.0, 130.0], [10.0, 20.0], [5e3, 7e3, 9e3])
    np.testing.assert_array_equal(np.load(out), ref)


@pytest.mark.parametrize("doc, args, field_name", [
    ({"nodes": [{"range_km": 0.0, **env_keys()}, {"range_km": 0.0, **env_keys()}]}, (), "nodes[1].range_km"),
    ({"nodes": [{"range_km": 1.0, **env_keys()}]}, (), "nodes[0].range_km"),
    ({"nodes": [{"range_km": 0.0, **env_keys()}, {"range_km": 2.0, **env_keys(depth=-3.0)}]}, (), "nodes[1].water.depth"),
    ({"nodes": [{"range_km": 0.0, **env_keys()}, {"range_km": 2.0, "water": {}}]}, (), "nodes[1].sediment"),
    ({**env_keys(), "bathymetry": [[0.0, 70.0], [3.0, 0.0]]}, (), "bathymetry[1].depth"),
    ({**env_keys(), "bathymetry": "deep"}, (), "bathymetry"),
    ({**env_keys(), "bathymetry": [[0.0, 70.0], [10.0, 40.0]]}, ("--depths", "10:50:10"), "--depths[4]"),
])
def test_bad_tracks_get_one_line_and_exit_2_with_nothing_written(tmp_path, doc, args, field_name, capsys):
    from datagen.cli import main  # in process: the command table and its one-line errors, without a start-up each
    out = tmp_path / "p.npy"
    code = main(["field", "--env", str(track_yaml(tmp_path, doc)), "--out", str(out), *args])
    lines = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and lines[0].startswith(f"error: {field_name}:"), lines
    assert not out.exists() and list(tmp_path.iterdir()) == [tmp_path / "track.yaml"]


def test_track_checks_in_the_library():
    with pytest.raises(ConfigError, match="receiver_height"):
        Track((0.0, 1.0), (BASELINE, BASELINE.replace(receiver_height_m=1.0)))
    tr = wedge(70.0, 40.0, 10000.0)
    with pytest.raises(ConfigError, match=r"the water depth at 10 km"):
        tr.check_positions([45.0], [2000.0, 10000.0, 12000.0], range_unit=("km", 1000.0))
    tr.check_positions([45.0], [2000.0, 4000.0])  # 46 m of water at 4 km: in the water
