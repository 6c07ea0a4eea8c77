# The demo of hexdesign before 0.1 (kept for the workspace and index tests, whose
# designs and heights are in its length units): Merlet 1995 angles, strokes 25 to 50
# (a ratio of 2, wider than real actuators), the paper's trajectories 0 and 2 and a
# tilted lift.
name: strokes 25-50 (the demo before 0.1)
euler: ZXZ
legs:
  - {alpha: 35,  beta: 85,  rho_min: 25, rho_max: 50}
  - {alpha: 145, beta: 95,  rho_min: 25, rho_max: 50}
  - {alpha: 155, beta: 205, rho_min: 25, rho_max: 50}
  - {alpha: 265, beta: 215, rho_min: 25, rho_max: 50}
  - {alpha: 275, beta: 325, rho_min: 25, rho_max: 50}
  - {alpha: 25,  beta: 335, rho_min: 25, rho_max: 50}
trajectories:
  - name: paper trajectory 0
    orientation: [0, 0, 0]
    path: [[0, 0, 20], [10, 10, 20]]
  - name: paper trajectory 2
    orientation: [0, 20, 0]
    path: [[5, 0, 20], [-10, 10, 20]]
  - name: tilted lift
    orientation: [30, 10, -30]
    path: [[0, 0, 25], [0, 0, 35]]
