# A 7 x 8 variant of the paper layout (same 15 pods, denser reward): quick experiments.
defaults:
  - /env_schema@_here_
  - _self_

name: paper-compact
layout: paper-compact
