# An actuator catalogue on the built-in demo, with a load case and a force criterion:
# each actuator gives rho_min = retracted_length, rho_max = retracted_length + stroke,
# tried at three nominal heights. 4 actuators x 3 heights = 12 variants.
name: demo actuator catalogue
problem: {example: demo}
parameters:
  height:
    path: trajectories[*].path[*][2]
    shift: true
    values: [-3, 0, 3]
actuators:
  - {name: LA-25-20, retracted_length: 25, stroke: 20, peak_force: 800, peak_speed: 40, mass: 1.1, price: 310}
  - {name: LA-25-25, retracted_length: 25, stroke: 25, peak_force: 800, peak_speed: 40, mass: 1.3, price: 360}
  - {name: LA-24-30, retracted_length: 24, stroke: 30, peak_force: 600, peak_speed: 60, mass: 1.4, price: 420}
  - {name: HD-26-30, retracted_length: 26, stroke: 30, peak_force: 2000, peak_speed: 25, mass: 2.9, price: 690}
load:
  mass: 20                       # kg on the platform, at its centre
  speed: 15                      # the platform speed needed along every trajectory
criterion:
  name: force                    # the largest actuator force, at the deepest design
  samples: 9
