import prrr

exp = prrr.load_experiment({"name": "short", "trajectory": {"start": [0.38, 0.144], "end": [0.42, 0.144]}})
study = prrr.run_study(exp, mujoco=False)  # the paper's four variants on 41 points of its line
for name in study.names:
    s = study.variant(name).summary()
    print(f"{name}: peak |tau| {s.peak_torque_norm:.1f} N·m at x = {s.peak_at_x:.3f} m")
frame = study.to_frame()  # trajectory.csv as a pandas DataFrame (the frames extra)
print(frame.groupby("variant", sort=False)["objective"].max())
study.write("results/short", figures=False, video=False)  # as `prrr run --no-figures --no-video` writes them
