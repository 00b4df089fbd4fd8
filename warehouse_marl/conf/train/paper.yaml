# Paper scale: the schema's defaults (warehouse_marl/config.py TrainConfig), 1M env steps per run
# (the x axis of Figures 12-17).
defaults:
  - /train_schema@_here_
  - _self_

name: paper
