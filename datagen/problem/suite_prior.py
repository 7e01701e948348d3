"""The mismatch suite's stated prior: the spans each of its factors draws from (datagen.generation.mismatch
draws the suite; infer.trial takes its summer water, airgun and coloured noise from the same spans, so
the sea trial departs from the training grid as the suite's factors do). Units: m, m/s, s, dB."""

PER_ENV = (4, 8)  # source depths x ranges drawn per environment
PRIOR = {
    "positions": {"range_m": [1000.0, 20000.0], "depth_m": [2.0, 60.0], "per_environment": list(PER_ENV)},
    "seabed": {"widen": 0.5, "sediment_density_g_cm3": [1.5, 1.85], "sediment_attenuation_db_wl": [0.005, 0.2],
               "basement_density_g_cm3": [1.5, 2.2], "basement_attenuation_db_wl": [0.02, 0.4]},
    "ssp-summer": {"surface_m_s": [1505.0, 1525.0], "mixed_layer_m": [5.0, 25.0], "thermocline_m": [10.0, 25.0],
                   "bottom_m_s": [1475.0, 1485.0]},
    "ssp-winter": {"surface_m_s": [1465.0, 1480.0], "gradient_per_s": [0.05, 0.25]},
    "range-dependent": {"node_m": 2000.0, "step_m": 1.5, "out_to_m": 20000.0},
    "snr_db": [5.0, 10.0, 15.0, 20.0],
    "coloured": {"db_per_octave": [-9.0, -3.0]},
    "ship": {"beyond_m": [100.0, 500.0], "depth_m": [3.0, 6.0], "spectrum_log_sd": 0.5},
    "airgun": {"bubble_period_s": [0.05, 0.1], "bubble_ratio": [0.3, 0.7]},
}
