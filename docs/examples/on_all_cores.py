import prrr


def main() -> None:
    exp = prrr.load_experiment(
        {
            "name": "cores",
            "trajectory": {"start": [0.38, 0.144], "end": [0.39, 0.144]},
            "variants": [{"name": "3-RRR", "redundant_legs": []}, {"name": "2-DOKR", "redundant_legs": [1, 2]}],
        }
    )
    study = prrr.run_study(exp, mujoco=False, workers=None)  # all cores: one variant per worker process
    print(f"{len(study.variants)} variants in {study.seconds:.1f} s")


if __name__ == "__main__":  # the workers import this file again: only the guarded part must not run there
    main()
