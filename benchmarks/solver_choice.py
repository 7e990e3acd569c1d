"""Which gradient solver the dynamic optimiser uses: SciPy's SLSQP against IPOPT (CasADi), measured.

Run: ``.venv/bin/python -m benchmarks.solver_choice [--repeats 3]`` (needs ``pip install casadi``; prints
one line per run and exits 0). Not part of ``python -m benchmarks``: it decides a dependency, once.

The case of :mod:`benchmarks.bench_dynamic_optim` (the 3-DOKR on the paper's line in 0.25 s, trapezoidal),
the same smoothed quasi-static starts (the path DP's and the GA's), the same variables, objective, exact
gradient and rate-limit rows (:class:`prrr.optim.dynamic._Program`), one BLAS thread for both; IPOPT with a
limited-memory Hessian (the model is NumPy, so CasADi cannot differentiate it twice) through CasADi
callbacks. Reported per run: CPU and wall seconds, iterations, evaluations, the objective reached.
"""

from __future__ import annotations

import argparse
import sys
import time
from typing import Any

import numpy as np

from benchmarks.bench_dynamic_optim import problem, quasi_static_starts
from prrr.core.splines import fit_coefficients, spline_basis
from prrr.optim.dynamic import DynamicSettings, _Program, _solve, schedule_of
from prrr.optim.dynamic_terms import DynamicProblem, score


def _ipopt(prob: DynamicProblem, basis: Any, z0: np.ndarray) -> tuple[np.ndarray, int, int]:
    import casadi as ca

    prog = _Program(prob, basis, z0)
    x0 = prog.x_of(z0)
    n = x0.size

    class Gradient(ca.Callback):
        def __init__(self) -> None:
            ca.Callback.__init__(self)
            self.construct("gradient", {})

        def get_n_in(self) -> int:
            return 2

        def get_n_out(self) -> int:
            return 1

        def get_sparsity_in(self, i: int) -> Any:
            return ca.Sparsity.dense(n, 1) if i == 0 else ca.Sparsity.dense(1, 1)

        def get_sparsity_out(self, i: int) -> Any:
            return ca.Sparsity.dense(1, n)

        def eval(self, arg: Any) -> Any:
            return [ca.DM(prog.gradient(np.array(arg[0]).ravel())).T]

    class Objective(ca.Callback):
        def __init__(self) -> None:
            ca.Callback.__init__(self)
            self.gradient = Gradient()
            self.construct("objective", {})

        def get_n_in(self) -> int:
            return 1

        def get_n_out(self) -> int:
            return 1

        def get_sparsity_in(self, i: int) -> Any:
            return ca.Sparsity.dense(n, 1)

        def get_sparsity_out(self, i: int) -> Any:
            return ca.Sparsity.dense(1, 1)

        def eval(self, arg: Any) -> Any:
            return [prog.objective(np.array(arg[0]).ravel())]

        def has_jacobian(self) -> bool:
            return True

        def get_jacobian(self, name: str, inames: Any, onames: Any, opts: Any) -> Any:
            return self.gradient

    objective = Objective()
    x = ca.MX.sym("x", n)
    nlp: dict[str, Any] = {"x": x, "f": objective(x)}
    bounds: dict[str, Any] = {"lbx": 0.0, "ubx": 1.0}
    if prog.linear is not None:
        mat, off = prog.linear
        nlp["g"] = ca.mtimes(ca.DM(mat), x) + ca.DM(off)
        bounds |= {"lbg": 0.0, "ubg": np.inf}
    options = {"ipopt.hessian_approximation": "limited-memory", "ipopt.tol": 1e-9, "ipopt.max_iter": 500}
    solver = ca.nlpsol("s", "ipopt", nlp, options | {"ipopt.print_level": 0, "print_time": 0})
    out = solver(x0=x0, **bounds)
    return prog.z_of(np.array(out["x"]).ravel()), prog.evaluations, int(solver.stats()["iter_count"])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--resolution", type=int, default=21, help="the path DP's lattice per rail (default 21)")
    args = ap.parse_args(argv)
    try:
        import casadi  # noqa: F401
    except ImportError:
        print("casadi is not installed: pip install casadi", file=sys.stderr)
        return 0
    import scipy.optimize  # noqa: F401 - loaded before the thread limit
    from threadpoolctl import threadpool_limits

    base = problem((1, 2, 3), 231)
    starts, _ = quasi_static_starts(base, args.resolution)
    settings = DynamicSettings()
    basis = spline_basis(base.times, settings.coefficients, settings.degree, base.rest)
    with threadpool_limits(limits=1, user_api="blas"):
        for speed in (None, 0.5):
            prob = DynamicProblem(base.manip, base.path, base.times, rail_speed_max=speed)
            zs = {k: fit_coefficients(basis, v, prob.lower, prob.upper) for k, v in starts.items()}
            for rep in range(args.repeats):
                for start, z0 in zs.items():
                    for name, solve in (("ipopt", _ipopt), ("slsqp", lambda p, b, z: _solve(p, b, z, settings))):
                        c, w = time.process_time(), time.perf_counter()
                        z, evaluations, iterations = solve(prob, basis, z0)
                        cpu, wall = time.process_time() - c, time.perf_counter() - w
                        value = score(prob, *schedule_of(basis, z)).value
                        print(
                            f"rail_speed_max {speed} repeat {rep} start {start} {name}: CPU {cpu:.3f} s, wall "
                            f"{wall:.3f} s, {iterations} iterations, {evaluations} evaluations, objective {value:.4f}",
                            flush=True,
                        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
