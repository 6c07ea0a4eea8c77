# An actuator catalogue on the built-in demo, with a load case and a force criterion:
# each actuator gives rho_min = retracted_length, rho_max = retracted_length + stroke,
# tried at three working heights (the demo's 430 mm, 30 mm lower and higher).
# Lengths in mm, forces in N, speeds in mm/s. 4 actuators x 3 heights = 12 variants.
name: demo actuator catalogue
problem: {example: demo}
parameters:
  height:
    path: trajectories[*].path[*][2]
    shift: true
    values: [-30, 0, 30]
actuators:
  - {name: LA-400-200, retracted_length: 400, stroke: 200, peak_force: 800, peak_speed: 40, mass: 1.1, price: 310}
  - {name: LA-400-250, retracted_length: 400, stroke: 250, peak_force: 800, peak_speed: 40, mass: 1.3, price: 360}
  - {name: LA-390-300, retracted_length: 390, stroke: 300, peak_force: 600, peak_speed: 60, mass: 1.4, price: 420}
  - {name: HD-410-280, retracted_length: 410, stroke: 280, peak_force: 2000, peak_speed: 25, mass: 2.9, price: 690}
load:
  mass: 20                       # kg on the platform, at its centre
  speed: 15                      # the platform speed needed along every trajectory
criterion:
  name: force                    # the largest actuator force, at the deepest design
  samples: 9
