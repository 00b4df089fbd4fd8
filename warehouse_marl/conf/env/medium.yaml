# RWARE's generated "medium" warehouse (column height 8), 2 robots, as rware-medium-2ag-v2.
defaults:
  - base_env
  - _self_

name: medium
layout: medium
n_agents: 2
max_steps: 500
