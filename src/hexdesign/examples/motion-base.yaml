# hexdesign problem: a driving-simulator motion base that turns about the driver's head.
#
# Lengths in metres, angles in degrees.
#
# Where the numbers come from (approximate, from published data, no copy of a
# datasheet at hand): the excursions are of the class of the MOOG 6DOF2000E
# electric motion base (published: roll, pitch and yaw of about +-20 degrees,
# heave of about +-0.18 m, legs of roughly 1.7 m to 2.6 m between joint
# centres once the stroke is counted); here every rotation is +-12 degrees (the
# range a driving simulator uses for sustained cues) and the heave +-0.1 m,
# with the driver's head, the pivot, 1.0 m above the platform centre. The
# attachment angles (pairs 20 degrees apart, base pairs at 0/120/240 degrees and
# platform pairs at 60/180/300 degrees) and the joint cones (45 degrees about
# the vertical of each plate) are the usual layout of such bases, not the
# manufacturer's drawings. The benchmark benchmarks/motions.py uses this file.
name: motion base about the driver's head (metres)
units: m
euler: ZXZ

joints:
  base:
    frame: radial
    cone: {axis: [0, 0, 1], half_angle: 45}
  platform:
    frame: radial
    cone: {axis: [0, 0, -1], half_angle: 45}

legs:
  - {alpha: 350, beta: 310, rho_min: 1.62, rho_max: 2.62}
  - {alpha: 10, beta: 50, rho_min: 1.62, rho_max: 2.62}
  - {alpha: 110, beta: 70, rho_min: 1.62, rho_max: 2.62}
  - {alpha: 130, beta: 170, rho_min: 1.62, rho_max: 2.62}
  - {alpha: 230, beta: 190, rho_min: 1.62, rho_max: 2.62}
  - {alpha: 250, beta: 290, rho_min: 1.62, rho_max: 2.62}

workspaces:
  - name: cues about the head
    centre: [0, 0, 1.75]            # platform centre at the neutral pose, base frame
    translation: {z: [-0.1, 0.1]}   # heave
    rotation: {x: [-12, 12], y: [-12, 12], z: [-12, 12]}
    pivot: [0, 0, 1.0]              # the driver's head, platform frame
