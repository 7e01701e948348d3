# The depth model's scaling sweep (mini-scaling-depth.yaml's first four width-16 budgets) again in the mini's
# recipe of issue 39 (chapters 192: any 1/192 of an epoch draws from every training environment; one-hot
# depth labels, soft_label_bins' default, as the coverage sweep chose; read by the posterior median),
# beside the old recipe (whole records, argmax beside the median) at three of them, so those budgets
# are paired on the same in-prior suite (b4 is make mini's budget):
#   python -m datagen mismatch --config mini --out out/suite-scaling --samples 8192 --seed 7 --factors in-prior
#   python -m oceanloc sweep --sweep mini-scaling-recipe-depth --data out/mini/data --out out/scaling-recipe-depth --mismatch out/suite-scaling
# fp32, as every scaling point.
config: mini
models: [ResNet50-2-2-D]
common: {trainer: {precision: 32-true}, model: {width: 16}}
variants:
  recipe-b1:  {schedule: {epochs: {depth: 0.015}}, loader: {chapters: 192}}
  recipe-b2:  {schedule: {epochs: {depth: 0.03}},  loader: {chapters: 192}}
  recipe-b3:  {schedule: {epochs: {depth: 0.06}},  loader: {chapters: 192}}
  recipe-b4:  {schedule: {epochs: {depth: 0.12}},  loader: {chapters: 192}}
  records-b2: {schedule: {epochs: {depth: 0.03}},  loader: {chapters: 1}}
  records-b3: {schedule: {epochs: {depth: 0.06}},  loader: {chapters: 1}}
  records-b4: {schedule: {epochs: {depth: 0.12}},  loader: {chapters: 1}}
