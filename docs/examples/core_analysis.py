import numpy as np

import prrr

m = prrr.Manipulator(redundant_legs=[1, 2])  # the 2-DOKR 3-PRRR of the paper
pose = np.array([[0.30, 0.144, 0.0], [0.45, 0.144, 0.0]])  # (..., 3): x [m], y [m], phi [rad]
rho = m.full_rho(np.array([[0.06, 0.08], [0.05, 0.10]]))  # (..., 3) [m], 0 for legs without a rail
legs = prrr.inverse_kinematics(m, pose, rho)  # theta, A, B, C, n, reachable
e = prrr.efforts(m, legs, [-46.46, 0.0, 0.0])  # tau [N·m] (3 legs), force [N] (rails), singular, unreachable
value = prrr.objective_of(m, e)  # Eq. 15: tau·tau [N²·m²], shape (2,) (prrr.objective_values from pose and rho)
J = prrr.jacobians(m, legs)  # Jx (...,3,3), Jq (...,3,5), J = -Jx^-1 Jq
ind = prrr.indicators(m, legs)  # det, cond, Type I, classification
g = prrr.Manipulator(  # a general one: rail origins O_i, platform joints C_i about P, rails anywhere
    base_points=[[0.0, 0.0], [0.56, 0.04], [0.22, 0.52]],
    platform_points=[[-0.07, -0.045], [0.085, -0.035], [-0.015, 0.075]],
    rail_angles=np.radians([75, 165, -60]),
    rail_limits=[(-0.05, 0.05), (-0.04, 0.06), (-0.06, 0.03)],
)
