"""The numbers the paper states (Niu et al., JASA 146(1), 211-222, 2019, Sec. III D and IV), for the
report's comparison columns."""

PAPER = {
    "step1_accuracy_percent": {"case1": 97.9, "case2": 97.9, "case3": 94.8, "case4": 95.8},  # Fig. 7
    "range_mae_km": {"case1": 0.08, "case2": 0.14, "case3": 0.15, "case4": 0.11},  # Fig. 8 a-d, ResNet50-2-2-R
    "depth_mae_m": {"case1": 0.4, "case2": 0.2, "case3": 0.2, "case4": 0.5},  # Fig. 8 e-h, ResNet50-2-2-D
    "snr_range_mae_km": {"5": 1.09, "20": 0.02},  # Fig. 10, case 3, trained without noise
    "snr_depth_mae_m": {"5": 20.0, "20": 0.13},
    "snr_step1_accuracy_percent_at_15db": 95.0,
    "prediction_s_per_sample": 0.125,  # one i7 core
    "saga_s_per_sample": 600.0,  # focalized MFP (SAGA)
    "sea_experiment": {  # Sec. IV, Figs. 12 and 13: 80 pulses, 3-16 km
        "range_mae_km": {"deep_learning": 0.70, "saga_focalized_mfp": 1.54},
        "depth_mae_m": {"deep_learning": 7.7, "saga_focalized_mfp": 8.1},
        "fraction_range_error_below_1p5_km_percent": {"deep_learning": 88.8, "saga_focalized_mfp": 78.8},
        "fraction_depth_error_below_10_m_percent": {"deep_learning": 83.8, "saga_focalized_mfp": 87.5},
    },
}


#: the test environments of Table 4, as the grid configs name them
CASES = ("case1", "case2", "case3", "case4")
