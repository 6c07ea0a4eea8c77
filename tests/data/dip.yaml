# A segment along which det J dips towards zero without a root, for designs about
# (R1, r1) = (346.6, 219.2): its Bernstein coefficients over the whole segment
# change sign although det J does not (found by a random search over segments).
# The test of the singularity-free region's lambda pieces uses it.
name: det J dips on a segment
units: mm
euler: ZXZ
legs:
  - {alpha: 35,  beta: 85,  rho_min: 410, rho_max: 650}
  - {alpha: 145, beta: 95,  rho_min: 410, rho_max: 650}
  - {alpha: 155, beta: 205, rho_min: 410, rho_max: 650}
  - {alpha: 265, beta: 215, rho_min: 410, rho_max: 650}
  - {alpha: 275, beta: 325, rho_min: 410, rho_max: 650}
  - {alpha: 25,  beta: 335, rho_min: 410, rho_max: 650}
trajectories:
  - name: dip
    orientation: [-32.59, 28.92, -18.2]
    path: [[202.5, 367.5, 197.5], [348.6, -23.0, 166.7]]
window: {R1: [0, 500], r1: [0, 500]}
