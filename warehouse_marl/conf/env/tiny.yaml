# RWARE's generated "tiny" warehouse (column height 8), 2 robots, as rware-tiny-2ag-v2.
defaults:
  - base_env
  - _self_

name: tiny
layout: tiny
n_agents: 2
max_steps: 500
