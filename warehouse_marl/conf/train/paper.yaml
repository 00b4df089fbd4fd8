# Paper scale: 1M env steps per run (the x axis of Figures 12-17).
defaults:
  - base_train
  - _self_

name: paper
total_steps: 1000000
eval_every: 50000
eval_episodes: 5
checkpoint_every: 50000
device: cpu
torch_threads: 1
progress: true
