# The paper's warehouse (section 4.1): 15 pods, 2 robots, one fixed destination, parallel aisles.
# Figure 10 is not in the text: this 11 x 10 layout is our reconstruction (DESIGN.md).
defaults:
  - base_env
  - _self_

name: paper
layout: paper
n_agents: 2
max_steps: 500           # RWARE default episode length
