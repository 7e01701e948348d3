# Niu, Gong, Ozanich, Gerstoft, Wang & Li, J. Acoust. Soc. Am. 146(1), 211-222 (2019): training grid, positions, validation and test
# environments, and the nine ResNet50 models. Loaded and checked by datagen.grids.load_config.
# Units are the paper's: m, m/s, g/cm3, dB/wavelength; ranges in km as in Tables 2 and 3.
# A triple [lower, upper, count] is `count` uniformly spaced values from lower to upper.

n_environments: 139392        # 11 x 8 x 11 x 4 x 4 x 9 (Sec. III A); checked against the grid

# Shared by every environment below (an environment may override any of it).
# The paper uses an SSP measured in the Yellow Sea in winter (Fig. 4) but publishes no numbers,
# so isovelocity 1480 m/s stands in. Below 73 m the last speed holds.
water:
  ssp: [[0.0, 1480.0], [73.0, 1480.0]]   # [depth m, sound speed m/s]
  density: 1.0                            # g/cm3
  attenuation: 0.0                        # dB/wavelength
receiver_height: 0.2                      # m above the bottom (Sec. III A)

grid:                                     # Table 2, training set
  water:
    depth:       [68.0, 73.0, 11]         # m
  sediment:
    thickness:   [2.0, 30.0, 8]           # m
    speed:       [1550.0, 1650.0, 11]     # m/s
    density:     [1.55, 1.70, 4]          # g/cm3
    attenuation: [0.01, 0.10, 4]          # dB/wavelength
  basement:
    speed:       [1650.0, 1890.0, 9]      # m/s
    density:     [1.8, 1.8, 1]            # g/cm3, fixed
    attenuation: [0.05, 0.05, 1]          # dB/wavelength, fixed

positions:                                # Table 2 (training and validation) and Sec. III A
  freqs_hz:        [100.0, 200.0, 101]
  source_depths_m: [2.0, 60.0, 30]
  ranges_km:       [1.0, 20.0, 191]

validation:                               # Table 2, validation set
  water:    {depth: 69.0}
  sediment: {thickness: 15.0, speed: 1638.0, density: 1.68, attenuation: 0.05}
  basement: {speed: 1811.0, density: 1.8, attenuation: 0.05}

test_cases:                               # Table 4
  case1:
    water:    {depth: 69.2}
    sediment: {thickness: 8.3, speed: 1585.0, density: 1.64, attenuation: 0.03}
    basement: {speed: 1690.0, density: 1.81, attenuation: 0.04}
  case2:
    water:    {depth: 72.7}
    sediment: {thickness: 19.5, speed: 1637.0, density: 1.63, attenuation: 0.01}
    basement: {speed: 1792.0, density: 1.77, attenuation: 0.06}
  case3:
    water:    {depth: 70.3}
    sediment: {thickness: 12.0, speed: 1615.0, density: 1.62, attenuation: 0.02}
    basement: {speed: 1725.0, density: 1.75, attenuation: 0.03}
  case4:
    water:    {depth: 71.8}
    sediment: {thickness: 23.2, speed: 1623.0, density: 1.68, attenuation: 0.06}
    basement: {speed: 1821.0, density: 1.83, attenuation: 0.02}

labels:                                   # Sec. II C and III C
  step1_edges_km: [1.0, 5.0, 10.0, 15.0, 20.0]   # classes [1,5), [5,10), [10,15), [15,20]
  range_step_km: 0.1                      # step-2 range classes
  depth_classes_m: [2.0, 60.0, 30]        # step-2 depth classes, every 2 m

models:                                   # Table 3; class counts are checked against `labels`
  - {name: ResNet50-1,     task: interval, range_km: [1, 20],  classes: 4}
  - {name: ResNet50-2-1-R, task: range,    range_km: [1, 6],   classes: 51}
  - {name: ResNet50-2-1-D, task: depth,    range_km: [1, 6],   classes: 30}
  - {name: ResNet50-2-2-R, task: range,    range_km: [4, 11],  classes: 71}
  - {name: ResNet50-2-2-D, task: depth,    range_km: [4, 11],  classes: 30}
  - {name: ResNet50-2-3-R, task: range,    range_km: [9, 16],  classes: 71}
  - {name: ResNet50-2-3-D, task: depth,    range_km: [9, 16],  classes: 30}
  - {name: ResNet50-2-4-R, task: range,    range_km: [14, 20], classes: 61}
  - {name: ResNet50-2-4-D, task: depth,    range_km: [14, 20], classes: 30}

generate:                                 # datagen.plan: shards and evaluation sets (all keys optional)
  seed: 0                                 # shuffles environments into shards; seeds evaluation spectrum and noise
  envs_per_shard: 512                     # environments per shard group: 273 groups x 7 range blocks, 68-128 MB a shard
  snr_db: [5, 10, 15, 20]                 # SNR evaluation sets on case 3 (Sec. III D 4, Eq. 13), dB
  noise_realizations: 4                   # noisy copies of each SNR set: 1,028 samples an SNR, intervals over all
