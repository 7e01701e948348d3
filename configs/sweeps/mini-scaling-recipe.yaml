# The scaling sweep's width-16 points again in the mini's recipe of issue 39 (chapters 192: any
# 1/192 of an epoch draws from every training environment; range trained on Gaussian soft labels of
# 2 bins, depth not, as the coverage sweep chose; step-2 models read by the posterior median), beside
# the old recipe (whole records, one-hot, argmax beside the median) at the same budgets, so every
# budget is paired on the same in-prior suite:
#   python -m datagen mismatch --config mini --out out/suite-scaling --samples 8192 --seed 7 --factors in-prior
#   python -m oceanloc sweep --sweep mini-scaling-recipe --data out/mini/data --out out/scaling-recipe --mismatch out/suite-scaling
# The b1 budget is paired in the coverage sweep (docs/results/coverage.md); b4 has the new recipe only
# (the old's b4 point is docs/mini/scaling/'s). fp32, as every scaling point.
config: mini
models: [ResNet50-1, ResNet50-2-2-R]
common: {trainer: {precision: 32-true}, model: {width: 16}}
variants:
  recipe-b1:  {schedule: {epochs: {interval: 0.01, range: 0.025}}, loader: {chapters: 192}, loss: {soft_label_bins: {range: 2.0}}}
  recipe-b2:  {schedule: {epochs: {interval: 0.03, range: 0.05}},  loader: {chapters: 192}, loss: {soft_label_bins: {range: 2.0}}}
  recipe-b3:  {schedule: {epochs: {interval: 0.06, range: 0.1}},   loader: {chapters: 192}, loss: {soft_label_bins: {range: 2.0}}}
  recipe-b4:  {schedule: {epochs: {interval: 0.12, range: 0.2}},   loader: {chapters: 192}, loss: {soft_label_bins: {range: 2.0}}}
  records-b2: {schedule: {epochs: {interval: 0.03, range: 0.05}},  loader: {chapters: 1}}
  records-b3: {schedule: {epochs: {interval: 0.06, range: 0.1}},   loader: {chapters: 1}}
