legs:
  - &leg {alpha: 35, beta: 85, rho_min: 30, rho_max: 40}
  - *leg
trajectories:
  - path: [[0, 0, 20], [10, 10, 20]]
