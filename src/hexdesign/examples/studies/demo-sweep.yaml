# A grid study of the built-in demo (`hexdesign study demo-sweep.yaml --out sweep/`):
# how the longest leg length and the spacing of the base joints change the
# allowable region and the tolerance of the deepest design. 5 x 5 x 3 = 75 variants.
name: demo strokes and base spacing
problem: {example: demo}
parameters:
  rho_max:                       # every leg's longest length (mm)
    path: legs[*].rho_max
    range: [600, 700]
    steps: 5
  base_separation:               # the semi-regular 6-6 layout's base pairs (degrees)
    layout: base_separation
    range: [4, 28]
    steps: 5
  lift:                          # the whole motion moved up or down (a shift of every z, mm)
    path: trajectories[*].path[*][2]
    shift: true
    values: [-20, 0, 20]
layout:                          # the layout's fixed values (the paper's: 10, 10, 0)
  platform_separation: 10
  platform_offset: 0
