# Parameters of the whole pipeline, one section per concern (DVC tracks each stage's section).
# Profiles: see README ("Profiles"). Every key is validated; an unknown key is an error.
runtime: {}
data: {}
slam:
  icp:
    iterations: 10
    max_distance: 1.0
    initial_damping: 1.0e-4
    lambda_min: 0.5
    lambda_max: 2.0
    D: 1.0
    sigma: 1.0
    gate: paper
    step_sharpness: 1.0
    nu: 200.0
    backward: unroll
    normal_neighbours: 20
  loss:
    mode: waypoint
    rotation_weight: 1.0
gndnet: {}
dslr: {}
ae: {}
navigation: {}
