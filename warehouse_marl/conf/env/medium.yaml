# RWARE's generated "medium" warehouse (column height 8), 2 robots, as rware-medium-2ag-v2.
defaults:
  - /env_schema@_here_
  - _self_

name: medium
layout: medium
