# RWARE's generated "small" warehouse (column height 8), 2 robots, as rware-small-2ag-v2.
defaults:
  - /env_schema@_here_
  - _self_

name: small
layout: small
