"""The paper's definitions as data: grids and configs, labels (Table 3), features (Eqs. 2-4), the
observation model (source spectra, Eq. 13 noise) and the sensitivity of Eq. 11."""
