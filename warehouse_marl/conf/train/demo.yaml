# A few minutes on a laptop: shows the whole pipeline, not the paper's result.
defaults:
  - /train_schema@_here_
  - _self_

name: demo
total_steps: 30000
eval_every: 10000
eval_episodes: 2
checkpoint_every: 10000
