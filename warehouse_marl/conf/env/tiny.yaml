# RWARE's generated "tiny" warehouse (column height 8), 2 robots, as rware-tiny-2ag-v2.
defaults:
  - /env_schema@_here_
  - _self_

name: tiny
layout: tiny
