# hexdesign's built-in demo (`hexdesign demo`): the attachment angles of
# Merlet's 1995 paper (appendix), in millimetres, on actuators of a catalogue
# size: strokes from 410 to 650 mm (a ratio of 1.59, which real electric
# actuators reach), and three required motions at a working height of 430 mm:
# a 283 mm diagonal sweep, the opposite sweep with the platform tilted 12
# degrees, and a 120 mm lift, turned and tilted 6 degrees.
# Start your own problem from it: hexdesign examples demo > robot.yaml
name: demo (Merlet 1995 angles, strokes 410-650 mm)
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
  - name: sweep
    orientation: [0, 0, 0]
    path: [[-100, -100, 430], [100, 100, 430]]
  - name: tilted sweep
    orientation: [0, 12, 0]
    path: [[100, -100, 430], [-100, 100, 430]]
  - name: turned lift
    orientation: [30, 6, -30]
    path: [[0, 0, 370], [0, 0, 490]]
