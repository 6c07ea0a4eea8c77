# For each malformed file in tests/bad: where the error must be reported.
#   location: the key path of ProblemError.location ('' = the whole file)
#   line:     ProblemError.line (1-based), null when the file has no line to point at
#   match:    a regular expression that the message must match (re.search)
# tests/test_loading.py checks that every file here has an entry and vice versa.
rho_min_ge_max.yaml:
  location: "legs[2].rho_max"
  line: 5
  match: 'expected rho_max > rho_min = 40, got 40'
rho_min_negative.yaml:
  location: "legs[0].rho_min"
  line: 4
  match: 'expected a length >= 0, got -1'
rho_max_quoted_string.yaml:
  location: "legs[0].rho_max"
  line: 5
  match: 'expected a number, got string ''40'''
alpha_boolean.yaml:
  location: "legs[0].alpha"
  line: 3
  match: 'expected a number, got boolean true'
rho_max_nan.yaml:
  location: "legs[0].rho_max"
  line: 2
  match: 'expected a finite number, got nan'
path_infinite.yaml:
  location: "trajectories[0].path[1][1]"
  line: 7
  match: 'expected a finite number, got -inf'
magnitude_too_large.yaml:
  location: "trajectories[0].path[1][0]"
  line: 5
  match: 'magnitude at most 1e12, got 10000000000000'
integer_too_long.yaml:
  location: ""
  line: 2
  match: 'magnitude at most 1e12, got an integer of 5000 digits'
missing_legs.yaml:
  location: "legs"
  line: 2
  match: 'missing required key ''legs'''
missing_rho_max.yaml:
  location: "legs[0].rho_max"
  line: 2
  match: 'missing required key ''rho_max'''
unknown_top_key.yaml:
  location: "trajectory"
  line: 4
  match: 'unknown key ''trajectory'' \(did you mean ''trajectories''\?\); valid keys: name, euler, legs, trajectories'
unknown_leg_key.yaml:
  location: "legs[0].rhomax"
  line: 6
  match: 'unknown key ''rhomax''.*valid keys: alpha, beta, rho_min, rho_max, base_joint, platform_joint'
leg_not_mapping.yaml:
  location: "legs[1]"
  line: 3
  match: 'expected a mapping with keys alpha, beta, .*; got a list of 4 items'
legs_empty.yaml:
  location: "legs"
  line: 1
  match: 'expected at least one leg, got an empty list'
legs_not_list.yaml:
  location: "legs"
  line: 1
  match: 'expected a list, got a mapping'
trajectories_empty.yaml:
  location: "trajectories"
  line: 4
  match: 'expected at least one trajectory, got an empty list'
path_empty.yaml:
  location: "trajectories[0].path"
  line: 6
  match: 'expected at least one point, got an empty list'
point_two_coordinates.yaml:
  location: "trajectories[0].path[1]"
  line: 7
  match: 'expected 3 coordinates \[x, y, z\], got 2'
point_not_list.yaml:
  location: "trajectories[0].path[0]"
  line: 5
  match: 'expected a list of 3 coordinates \[x, y, z\], got integer 20'
orientation_two_angles.yaml:
  location: "trajectories[0].orientation"
  line: 5
  match: 'expected 3 angles \[psi, theta, phi\], got 2'
window_lo_ge_hi.yaml:
  location: "window.r1"
  line: 8
  match: 'expected \[lo, hi\] with lo < hi, got \[60, 0\]'
window_one_number.yaml:
  location: "window.r1"
  line: 6
  match: 'expected 2 numbers \[lo, hi\], got 1'
pyramid_zero_normal.yaml:
  location: "joints.base.pyramid[1]"
  line: 10
  match: 'expected a non-zero vector, got \[0, 0, 0\]'
pyramid_empty.yaml:
  location: "joints.base.pyramid"
  line: 8
  match: 'expected at least one face normal, got an empty list'
cone_zero_axis.yaml:
  location: "joints.platform.cone.axis"
  line: 8
  match: 'expected a non-zero vector'
half_angle_zero.yaml:
  location: "joints.base.cone.half_angle"
  line: 8
  match: 'expected 0 < half_angle <= 90 degrees, got 0'
half_angle_over_90.yaml:
  location: "joints.base.cone.half_angle"
  line: 10
  match: 'expected 0 < half_angle <= 90 degrees, got 120'
frame_unknown.yaml:
  location: "joints.base.frame"
  line: 8
  match: 'expected one of ''radial'', ''base'', got string ''world'''
base_joint_frame_platform.yaml:
  location: "joints.base.frame"
  line: 8
  match: 'expected one of ''radial'', ''base'' \(the frame ''platform'' is for platform joints\)'
platform_joint_frame_base.yaml:
  location: "legs[1].platform_joint.frame"
  line: 8
  match: 'expected one of ''radial'', ''platform'' \(the frame ''base'' is for base joints\)'
joint_without_limit.yaml:
  location: "joints.base"
  line: 8
  match: 'expected at least one of ''pyramid'', ''cone'', got neither'
interference_number.yaml:
  location: "interference"
  line: 6
  match: 'expected true, false or \{link_diameter: d\}, got integer 2'
link_diameter_negative.yaml:
  location: "interference.link_diameter"
  line: 6
  match: 'expected a length >= 0, got -0.5'
euler_repeated_axis.yaml:
  location: "euler"
  line: 1
  match: 'no two consecutive equal.*got ''ZZX'''
euler_mixed_case.yaml:
  location: "euler"
  line: 1
  match: 'all upper case \(intrinsic\) or all lower case \(extrinsic\).*got ''ZxZ'''
name_not_string.yaml:
  location: "name"
  line: 1
  match: 'expected a string, got integer 42'
duplicate_key.yaml:
  location: "legs[0].rho_max"
  line: 6
  match: 'expected each key once, got ''rho_max'' again \(first given on line 5\)'
alias_bomb.yaml:
  location: ""
  line: 7
  match: 'at most 1,000,000 YAML values with aliases expanded, got more \(an alias bomb\?\)'
deeply_nested.yaml:
  location: ""
  line: 2
  match: 'nested at most 32 deep'
yaml_syntax_error.yaml:
  location: ""
  line: 3
  match: 'invalid YAML: .*expected '','' or ''\}''.*while parsing a flow mapping'
tab_indentation.yaml:
  location: ""
  line: 2
  match: 'invalid YAML: .*cannot start any token.*it is a tab, and YAML indents with spaces'
top_level_list.yaml:
  location: ""
  line: 1
  match: 'expected a mapping at the top level, got a list of 2 items'
comments_only.yaml:
  location: ""
  line: null
  match: 'expected a mapping at the top level, got an empty document'
two_documents.yaml:
  location: ""
  line: 6
  match: 'expected a single document in the stream, but found another document'
boolean_key.yaml:
  location: ""
  line: 6
  match: 'expected keys that are strings, got boolean true'
unknown_tag.yaml:
  location: ""
  line: 6
  match: 'could not determine a constructor for the tag'
control_character.yaml:
  location: ""
  line: 6
  match: '(control|special) characters are not allowed, got character #x0007'
json_rho_max_string.json:
  location: "legs[0].rho_max"
  line: 3
  match: 'expected a number, got string ''40'''
json_duplicate_key.json:
  location: "legs"
  line: 3
  match: 'expected each key once, got ''legs'' again \(first given on line 1\)'
sexagesimal_alpha.yaml:
  location: "legs[0].alpha"
  line: 3
  match: "expected a number, got string '1:30': base-60 numbers are not read"
