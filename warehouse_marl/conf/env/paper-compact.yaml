# A 7 x 8 variant of the paper layout (same 15 pods, denser reward): quick experiments.
defaults:
  - base_env
  - _self_

name: paper-compact
layout: paper-compact
n_agents: 2
max_steps: 500
