# The mini reproduction with noise augmentation (beyond the paper, which trained on noiseless
# replicas): every training sample gets Eq. 13 noise at an SNR drawn uniformly in snr_db and a
# random source spectrum (datagen.observation.random_spectra). Same network and schedule as
# mini.yaml; `infer evaluate --compare` puts its SNR curves beside the noiseless models' (Fig. 10).
base: mini.yaml

augment:
  snr_db: [5.0, 25.0]           # dB
  spectrum: true
