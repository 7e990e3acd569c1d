import numpy as np

import prrr

exp = prrr.load_experiment("docs/examples/own_machine.yaml")
study = prrr.run_study(exp, workers=1, progress=True)  # the MuJoCo static check the file enables; bars on stderr
res = study.variant("2-DOKR")
print(res.poses.shape, res.rho.shape)  # (P, 3) poses [m, m, rad] and rails [m] (0 for a leg without a rail)
print(res.legs.theta[0], res.efforts.tau[0], res.efforts.force[0])  # [rad], [N·m], [N] at the first point
print(res.path_length[-1], res.singular.sum())  # s [m] of the last point, near-singular points
print(np.abs(res.sim.static.tau - res.efforts.tau).max())  # MuJoCo's static torques against the analytic ones
summary = res.summary()  # what summary.json says of the variant
print(summary.peak_torque_norm, summary.peak_pose, summary.rail_travel)
try:
    study.variant("4-DOKR")
except KeyError as exc:
    print(exc)  # names the variants there are
