name: general_machine
manipulator:
  base_points: [[0.0, 0.0], [0.56, 0.04], [0.22, 0.52]]
  platform_points: [[-0.07, -0.045], [0.085, -0.035], [-0.015, 0.075]]
  proximal: [0.22, 0.2, 0.21]
  distal: [0.2, 0.22, 0.2]
  working_mode: "+++"
  rail_angles_deg: [75, 165, -60]
  rail_limits: [[-0.05, 0.05], [-0.04, 0.06], [-0.06, 0.03]]
trajectory:
  arc: {center: [0.27, 0.2], radius: 0.06, start_deg: -90, end_deg: 120}
  phi_deg: [-10, 25]
  step: 0.002
variants:
  - {name: 3-RRR, redundant_legs: []}
  - {name: 1-DOKR, redundant_legs: [1]}
  - {name: 2-DOKR, redundant_legs: [1, 2]}
  - {name: 3-DOKR, redundant_legs: [1, 2, 3]}
mujoco: {static_check: true, replay: true}
video: {enabled: false}
