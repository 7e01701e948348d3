import copy

import numpy as np
import pytest
import yaml

from datagen.common.config_files import CONFIG_DIR
from datagen.common.errors import ConfigError
from datagen.physics.environment import Environment
from datagen.problem.grids import FREQS_HZ, RANGES_M, SOURCE_DEPTHS_M, load_config

PAPER_YAML = yaml.safe_load((CONFIG_DIR / "paper.yaml").read_text())


@pytest.fixture(scope="module")
def paper():
    return load_config("paper")


def test_position_constants_are_exact():
    assert FREQS_HZ.tolist() == [float(f) for f in range(100, 201)]
    assert SOURCE_DEPTHS_M.tolist() == [float(d) for d in range(2, 61, 2)]
    assert RANGES_M.tolist() == [float(r) for r in range(1000, 20001, 100)]
    assert (len(FREQS_HZ), len(SOURCE_DEPTHS_M), len(RANGES_M)) == (101, 30, 191)
    with pytest.raises(ValueError):
        RANGES_M[0] = 0.0


def test_paper_positions_equal_the_constants(paper):
    for got, want in ((paper.freqs_hz, FREQS_HZ), (paper.source_depths_m, SOURCE_DEPTHS_M), (paper.ranges_m, RANGES_M)):
        assert np.array_equal(got, want)


def test_paper_grid_is_table_2(paper):
    g = paper.grid
    assert len(g) == 139392 == 11 * 8 * 11 * 4 * 4 * 9
    assert g.shape == (11, 8, 11, 4, 4, 9, 1, 1)
    a = g.axes
    assert a["water_depth_m"].tolist() == [68.0, 68.5, 69.0, 69.5, 70.0, 70.5, 71.0, 71.5, 72.0, 72.5, 73.0]
    assert a["sediment_thickness_m"].tolist() == [2.0, 6.0, 10.0, 14.0, 18.0, 22.0, 26.0, 30.0]
    assert a["sediment_speed_m_s"].tolist() == [float(c) for c in range(1550, 1651, 10)]
    assert a["sediment_density_g_cm3"].tolist() == [1.55, 1.6, 1.65, 1.7]  # the decimal floats, no drift
    assert a["sediment_attenuation_db_wl"].tolist() == [0.01, 0.04, 0.07, 0.1]
    assert a["basement_speed_m_s"].tolist() == [float(c) for c in range(1650, 1891, 30)]
    assert a["basement_density_g_cm3"].tolist() == [1.8]
    assert a["basement_attenuation_db_wl"].tolist() == [0.05]
    for values in a.values():
        if len(values) > 2:
            np.testing.assert_allclose(np.diff(values), np.diff(values)[0], rtol=1e-12)
    assert g.fixed == {"ssp": ((0.0, 1480.0), (73.0, 1480.0)), "water_density_g_cm3": 1.0,
                       "water_attenuation_db_wl": 0.0, "receiver_height_m": 0.2}


def env(wd, st, ss, sd, sa, bs, bd, ba):
    return Environment(water_depth_m=wd, sediment_thickness_m=st, sediment_speed_m_s=ss, sediment_density_g_cm3=sd,
                       sediment_attenuation_db_wl=sa, basement_speed_m_s=bs, basement_density_g_cm3=bd,
                       basement_attenuation_db_wl=ba, ssp=((0.0, 1480.0), (73.0, 1480.0)), receiver_height_m=0.2)


def test_validation_and_test_cases_are_tables_2_and_4(paper):
    assert paper.validation == env(69.0, 15.0, 1638, 1.68, 0.05, 1811, 1.8, 0.05)
    assert paper.test_cases == {
        "case1": env(69.2, 8.3, 1585, 1.64, 0.03, 1690, 1.81, 0.04),
        "case2": env(72.7, 19.5, 1637, 1.63, 0.01, 1792, 1.77, 0.06),
        "case3": env(70.3, 12.0, 1615, 1.62, 0.02, 1725, 1.75, 0.03),
        "case4": env(71.8, 23.2, 1623, 1.68, 0.06, 1821, 1.83, 0.02),
    }


def test_models_table(paper):
    rows = [(m.name, m.task, m.interval_m, m.n_classes) for m in paper.models]
    assert rows == [
        ("ResNet50-1", "interval", (1000.0, 20000.0), 4),
        ("ResNet50-2-1-R", "range", (1000.0, 6000.0), 51), ("ResNet50-2-1-D", "depth", (1000.0, 6000.0), 30),
        ("ResNet50-2-2-R", "range", (4000.0, 11000.0), 71), ("ResNet50-2-2-D", "depth", (4000.0, 11000.0), 30),
        ("ResNet50-2-3-R", "range", (9000.0, 16000.0), 71), ("ResNet50-2-3-D", "depth", (9000.0, 16000.0), 30),
        ("ResNet50-2-4-R", "range", (14000.0, 20000.0), 61), ("ResNet50-2-4-D", "depth", (14000.0, 20000.0), 30),
    ]
    assert paper.model("ResNet50-1").edges_m == (1000.0, 5000.0, 10000.0, 15000.0, 20000.0)
    with pytest.raises(ConfigError):
        paper.model("ResNet50-3")


def test_mixed_radix_order(paper):
    g = paper.grid
    p0, p1, p9 = g.parameters(0), g.parameters(1), g.parameters(9)
    assert p0 == {"water_depth_m": 68.0, "sediment_thickness_m": 2.0, "sediment_speed_m_s": 1550.0,
                  "sediment_density_g_cm3": 1.55, "sediment_attenuation_db_wl": 0.01, "basement_speed_m_s": 1650.0,
                  "basement_density_g_cm3": 1.8, "basement_attenuation_db_wl": 0.05}
    assert p1 == {**p0, "basement_speed_m_s": 1680.0}  # Table 2's last varied parameter runs fastest
    assert p9 == {**p0, "sediment_attenuation_db_wl": 0.04}
    assert g.parameters(len(g) - 1)["water_depth_m"] == 73.0
    assert g.environment(9) == env(68.0, 2.0, 1550, 1.55, 0.04, 1650, 1.8, 0.05)


def test_table_and_index_of_invert_each_other(paper):
    g = paper.grid
    t = g.table()
    assert set(t) == set(g.names) and all(len(v) == len(g) for v in t.values())
    for i in (0, 1, 777, 98765, len(g) - 1):
        assert {k: v[i] for k, v in t.items()} == g.parameters(i)
        assert g.index_of(g.parameters(i)) == i
        assert g.index_of(g.environment(i)) == i
    assert np.array_equal(g.index_of(t), np.arange(len(g)))


def test_grid_lookup_errors(paper):
    g = paper.grid
    off = {**g.parameters(5), "sediment_speed_m_s": 1555.0}
    with pytest.raises(ConfigError, match="sediment_speed_m_s"):
        g.index_of(off)
    with pytest.raises(ConfigError, match="water_depth_m"):
        g.index_of({k: v for k, v in g.parameters(5).items() if k != "water_depth_m"})
    for i in (-1, len(g), 2.0):
        with pytest.raises(ConfigError):
            g.parameters(i)


def test_tiny_shares_everything_but_the_grid(paper):
    tiny = load_config(CONFIG_DIR / "tiny.yaml")
    assert len(tiny.grid) == 16
    assert tiny.models == paper.models and tiny.test_cases == paper.test_cases and tiny.validation == paper.validation
    assert np.array_equal(tiny.freqs_hz, FREQS_HZ)
    # shard settings are the one other difference: fewer environments per shard
    assert {**tiny.generate, "envs_per_shard": None} == {**paper.generate, "envs_per_shard": None}
    assert (tiny.generate["envs_per_shard"], paper.generate["envs_per_shard"]) == (4, 512)
    paper.grid.index_of(tiny.grid.table())  # every tiny environment is a paper environment


def write(tmp_path, raw, name="c.yaml"):
    path = tmp_path / name
    path.write_text(yaml.safe_dump(raw))
    return path


def edited(change):
    raw = copy.deepcopy(PAPER_YAML)
    change(raw)
    return raw


BAD = {
    "n_environments": lambda r: r.update(n_environments=139391),
    "colour": lambda r: r.update(colour="blue"),
    "validation": lambda r: r.pop("validation"),
    "grid.sediment.colour": lambda r: r["grid"]["sediment"].update(colour=[1, 2, 3]),
    "grid.sediment.speed": lambda r: r["grid"]["sediment"].update(speed=[-10.0, 1650.0, 11]),
    "grid.sediment.attenuation": lambda r: r["grid"]["sediment"].update(attenuation=[0.01, 20.0, 4]),
    "grid.water.depth.count": lambda r: r["grid"]["water"].update(depth=[68.0, 73.0, 0]),
    "grid.water.depth": lambda r: r["grid"]["water"].update(depth=[68.0, 73.0, 1]),
    "grid.basement.density": lambda r: r["grid"]["basement"].update(density=[1.9, 1.8, 2]),
    "positions.source_depths_m": lambda r: r["positions"].update(source_depths_m=[2.0, 68.0, 34]),
    "positions.ranges_km": lambda r: r["positions"].update(ranges_km=[0.5, 20.0, 196]),
    "positions.freqs_hz": lambda r: r["positions"].update(freqs_hz=[0.0, 200.0, 201]),
    "test_cases.case2.sediment.density": lambda r: r["test_cases"]["case2"]["sediment"].update(density=-1.6),
    "validation.basement.speed": lambda r: r["validation"]["basement"].pop("speed"),
    "validation.water": lambda r: r["validation"].update(water=69.0),
    "water.ssp[1].depth": lambda r: r["water"].update(ssp=[[0, 1480], [0, 1480]]),
    "receiver_height": lambda r: r.update(receiver_height=70.0),
    "models.ResNet50-2-2-R.classes": lambda r: r["models"][3].update(classes=70),
    "models.ResNet50-2-2-R.task": lambda r: r["models"][3].update(task="bearing"),
    "models (depth task)": lambda r: r["models"].pop(8),
    "labels.step1_edges_km": lambda r: r["labels"].update(step1_edges_km=[1, 10, 5, 20]),
}


@pytest.mark.parametrize("field", BAD)
def test_bad_config_names_the_field(tmp_path, field):
    with pytest.raises(ConfigError) as e:
        load_config(write(tmp_path, edited(BAD[field])))
    assert e.value.field == field


def test_source_must_be_shallower_than_every_water_depth(tmp_path):
    raw = edited(lambda r: r["grid"]["water"].update(depth=[50.0, 73.0, 47]))
    raw["n_environments"] = 139392 // 11 * 47
    with pytest.raises(ConfigError, match="50 m") as e:
        load_config(write(tmp_path, raw))
    assert e.value.field == "positions.source_depths_m"


def test_generate_section_is_passed_through_raw(tmp_path):
    settings = {"shard_environments": 64, "anything": {"nested": [1, 2]}}
    cfg = load_config(write(tmp_path, edited(lambda r: r.update(generate=settings))))
    assert cfg.generate == settings


def test_base_files(tmp_path):
    child = write(tmp_path, {"base": str(CONFIG_DIR / "paper.yaml"), "n_environments": 139392 // 9,
                             "grid": edited(lambda r: r["grid"]["basement"].update(speed=[1800.0, 1800.0, 1]))["grid"]})
    assert len(load_config(child).grid) == 139392 // 9
    write(tmp_path, {"base": "b.yaml"}, "a.yaml")
    write(tmp_path, {"base": "a.yaml"}, "b.yaml")
    with pytest.raises(ConfigError, match="base"):
        load_config(tmp_path / "a.yaml")


def test_missing_or_broken_file(tmp_path):
    with pytest.raises(ConfigError):
        load_config(tmp_path / "nope.yaml")
    (tmp_path / "bad.yaml").write_text("grid: [1, 2\n")
    with pytest.raises(ConfigError, match="valid YAML"):
        load_config(tmp_path / "bad.yaml")
