import numpy as np
import pytest

from datagen.common.errors import ConfigError
from datagen.physics.environment import BASELINE, Environment


def test_yaml_round_trip(tmp_path):
    p = tmp_path / "e.yaml"
    p.write_text(BASELINE.to_yaml())
    assert Environment.from_yaml(p) == BASELINE


def test_ssp_is_cut_at_the_bottom_and_held_constant_below_its_last_point():
    deep = BASELINE.replace(ssp=((0.0, 1500.0), (40.0, 1480.0)))
    water, sediment = deep.layers()
    assert water.depth_m.tolist() == [0.0, 40.0, 70.0] and water.speed_m_s.tolist() == [1500.0, 1480.0, 1480.0]
    long = BASELINE.replace(ssp=((0.0, 1500.0), (50.0, 1480.0), (90.0, 1440.0)))
    water, _ = long.layers()
    assert water.depth_m.tolist() == [0.0, 50.0, 70.0]
    np.testing.assert_allclose(water.speed_m_s, [1500.0, 1480.0, 1460.0])
    assert sediment.depth_m.tolist() == [70.0, 82.0] and BASELINE.receiver_depth_m == pytest.approx(69.8)


@pytest.mark.parametrize("changes, field", [
    ({"water_depth_m": 0.0}, "water.depth"),
    ({"sediment_speed_m_s": -1.0}, "sediment.speed"),
    ({"basement_attenuation_db_wl": -0.1}, "basement.attenuation"),
    ({"receiver_height_m": 70.0}, "receiver_height"),
    ({"ssp": ((5.0, 1480.0),)}, "water.ssp[0].depth"),
    ({"ssp": ((0.0, 0.0),)}, "water.ssp[0].speed"),
])
def test_invalid_values_name_field_value_and_range(changes, field):
    with pytest.raises(ConfigError) as e:
        BASELINE.replace(**changes)
    assert e.value.field == field
    assert "allowed" in str(e.value)
