# The paper's warehouse (section 4.1): 15 pods, 2 robots, one fixed destination, parallel aisles.
# Figure 10 is not in the text: this 11 x 10 layout is our reconstruction (docs/design.md).
defaults:
  - /env_schema@_here_
  - _self_

name: paper
layout: paper
