# The mini reproduction's grid: 2,904 Table 2 environments, 16.6 million samples, that spend their
# points where Fig. 5's sensitivity is: water depth, sediment thickness and sediment speed at Table
# 2's full resolution, the basement speed at 3 of its 9 values, sediment density and attenuation
# (the least sensitive) at one Table 2 value each. Against configs/mini-every-other.yaml (every
# other value of each axis, 2,880 environments) at the same recipe, ResNet50-2-2-R's range MAE on
# cases 1-4 fell from 0.35/0.55/0.38/0.45 to 0.21/0.52/0.29/0.29 km and step-1 accuracy held
# (docs/mini/README.md, configs/sweeps/mini-grid.yaml). Positions, validation and test
# environments, labels and models are the paper's (base file).
base: paper.yaml

n_environments: 2904          # 11 x 8 x 11 x 1 x 1 x 3 (x 1 x 1)

grid:
  water:
    depth:       [68.0, 73.0, 11]         # m, every 0.5 m (Table 2)
  sediment:
    thickness:   [2.0, 30.0, 8]           # m, every 4 m (Table 2)
    speed:       [1550.0, 1650.0, 11]     # m/s, every 10 m/s (Table 2)
    density:     [1.65, 1.65, 1]          # g/cm3, one Table 2 value
    attenuation: [0.04, 0.04, 1]          # dB/wavelength, one Table 2 value
  basement:
    speed:       [1650.0, 1890.0, 3]      # m/s, every 120 m/s (30)
    density:     [1.8, 1.8, 1]            # g/cm3
    attenuation: [0.05, 0.05, 1]          # dB/wavelength

generate:
  seed: 0
  envs_per_shard: 96
  snr_db: [5, 10, 15, 20]
  noise_realizations: 1
