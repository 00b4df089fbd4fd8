# RWARE's generated "small" warehouse (column height 8), 2 robots, as rware-small-2ag-v2.
defaults:
  - base_env
  - _self_

name: small
layout: small
n_agents: 2
max_steps: 500
