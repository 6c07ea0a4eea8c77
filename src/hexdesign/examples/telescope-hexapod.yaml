# hexdesign problem: a precision positioner whose tilts pivot far below the platform.
#
# Lengths in millimetres, angles in degrees.
#
# Where the numbers come from (approximate): the workspace is that of a
# telescope camera or secondary-mirror hexapod, as in the Rubin Observatory
# (LSST) camera hexapod's published ranges: a few millimetres of translation
# and tilts of a few tenths of a degree about a pivot metres away (here 2637 mm
# below the platform centre, the focal point's distance in the example of issue
# 16), with the platform centre 403.6 mm above the base plane. The leg lengths
# (530 mm to 590 mm) and the attachment angles (pairs 20 degrees apart) are
# representative of such an actuator layout, not the manufacturer's drawings.
name: telescope hexapod, pivot 2.6 m below the platform (millimetres)
units: mm
euler: ZXZ

legs:
  - {alpha: 350, beta: 310, rho_min: 530, rho_max: 590}
  - {alpha: 10, beta: 50, rho_min: 530, rho_max: 590}
  - {alpha: 110, beta: 70, rho_min: 530, rho_max: 590}
  - {alpha: 130, beta: 170, rho_min: 530, rho_max: 590}
  - {alpha: 230, beta: 190, rho_min: 530, rho_max: 590}
  - {alpha: 250, beta: 290, rho_min: 530, rho_max: 590}

workspaces:
  - name: focus and tilt range
    centre: [0, 0, 403.6]
    orientation: [0, 0, 0]
    translation: {x: [-1, 1], y: [-1, 1], z: [-2, 2]}
    rotation: {x: [-0.25, 0.25], y: [-0.25, 0.25], z: [-0.1, 0.1]}
    pivot: [0, 0, -2637]
