# Quasi-random samples of the built-in demo's layout and strokes (Sobol, seeded):
# `hexdesign synthesize demo-samples.yaml --out synth/` then searches the same
# bounds by differential evolution for the largest tolerance.
name: demo layout samples
problem: {example: demo}
parameters:
  rho_max:
    path: legs[*].rho_max
    range: [600, 700]            # mm
  base_separation:
    layout: base_separation
    range: [4, 28]
  platform_separation:
    layout: platform_separation
    range: [4, 28]
sampling: {method: sobol, n: 64, seed: 7}
