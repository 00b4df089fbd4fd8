# RWARE's generated "large" warehouse (column height 8), 2 robots, as rware-large-2ag-v2.
defaults:
  - /env_schema@_here_
  - _self_

name: large
layout: large
