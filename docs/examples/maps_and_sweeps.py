import prrr

maps = prrr.map_workspace("docs/examples/workspace_small.yaml", workers=1)  # out=...: write the folder too
for m in maps.maps:  # one PoseMap per variant: poses (N, 3), reachable, rho, tau, feasible, ...
    print(f"{m.name}: {int(m.reachable.sum())} of {len(m.poses)} poses reachable")

sweep = prrr.load_sweep("docs/examples/sweep_small.yaml")  # every design parsed and checked
result = prrr.run_sweep(sweep, "results/sweep_small", workers=1, figures=False)  # dask="local" for a LocalCluster
for design in result.designs:
    best = min(design.outcome.rows, key=lambda row: row.peak_torque_norm)
    print(design.design.id, design.design.values, best.variant, f"{best.peak_torque_norm:.2f} N·m")
