# RWARE's generated "large" warehouse (column height 8), 2 robots, as rware-large-2ag-v2.
defaults:
  - base_env
  - _self_

name: large
layout: large
n_agents: 2
max_steps: 500
