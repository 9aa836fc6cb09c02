#!/usr/bin/python3
"""scikit-learn side of bench/gpr (run by bench_gpr with Debian's /usr/bin/python3).

argv[1]: JSON plan written by bench_gpr: data files and the operations to time, with the
same kernel (C * RBF(ARD) + White, normalize_y), the same number of optimisations and the
same evaluation cap per optimisation as the C++ side. Prints one JSON object: seconds per
operation, keyed like the C++ benchmarks (wall clock; "/cpu": process CPU time, all threads).
"""
import json
import sys
import time

import numpy as np
from scipy.optimize import fmin_l_bfgs_b, minimize
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel


def load(path):
    a = np.loadtxt(path, delimiter=",", skiprows=1)
    return a[:, :3], a[:, 3]


def kernel(d):
    return ConstantKernel(1.0, (1e-4, 1e4)) * RBF([1.0] * d, (1e-3, 1e3)) + WhiteKernel(0.1, (1e-8, 1e2))


EVALS = [0]


def capped(maxeval):
    def opt(obj_func, initial_theta, bounds):
        def counted(theta):
            EVALS[0] += 1
            return obj_func(theta)
        theta, f, _ = fmin_l_bfgs_b(counted, initial_theta, bounds=bounds, maxfun=maxeval)
        return theta, f
    return opt


def scaled(X):
    m, s = X.mean(axis=0), X.std(axis=0)
    s[s == 0] = 1
    return m, s


def fitted(X, y, restarts, maxeval):
    m, s = scaled(X)
    gp = GaussianProcessRegressor(kernel(X.shape[1]), normalize_y=True, n_restarts_optimizer=restarts - 1,
                                  optimizer=capped(maxeval), random_state=0)
    gp.fit((X - m) / s, y)
    return gp, m, s


def main():
    plan = json.load(open(sys.argv[1]))
    out = {}
    for op in plan["ops"]:
        X, y = load(op["data"])
        name = op["name"]
        if op["kind"] == "fit":
            EVALS[0] = 0
            t0, c0 = time.perf_counter(), time.process_time()
            gp, _, _ = fitted(X, y, op["starts"], op["maxeval"])
            out[name + "/evals"] = EVALS[0]
            out[name] = time.perf_counter() - t0
            out[name + "/cpu"] = time.process_time() - c0
            out[name + "/lml"] = float(gp.log_marginal_likelihood_value_)
            continue
        gp = GaussianProcessRegressor(kernel(3), normalize_y=True, optimizer=None)
        m, s = scaled(X)
        gp.fit((X - m) / s, y)
        if op["kind"] == "lml":
            theta = np.array(op["theta"])
            reps = op["reps"]
            t0, c0 = time.perf_counter(), time.process_time()
            for _ in range(reps):
                v, _ = gp.log_marginal_likelihood(theta, eval_gradient=True)
            out[name] = (time.perf_counter() - t0) / reps
            out[name + "/cpu"] = (time.process_time() - c0) / reps
            out[name + "/lml"] = float(v)
        elif op["kind"] == "predict":
            P = (np.array(op["points"]) - m) / s
            reps = op.get("reps", 20)
            t0, c0 = time.perf_counter(), time.process_time()
            for _ in range(reps):
                if op.get("single"):  # one call per point, like GpModel::predict
                    for k in range(len(P)):
                        gp.predict(P[k:k + 1], return_std=True)
                else:  # all points in one call, like GpModel::predict_batch
                    gp.predict(P, return_std=True)
            out[name] = (time.perf_counter() - t0) / (reps * len(P))
            out[name + "/cpu"] = (time.process_time() - c0) / (reps * len(P))
        elif op["kind"] == "add":
            # scikit-learn has no incremental update: adding a trial is a refit at fixed
            # hyperparameters (optimizer=None) on n + 1 trials.
            Xa = np.vstack([X, X[:1] + 0.01])
            ya = np.append(y, y[0])
            g2 = GaussianProcessRegressor(gp.kernel_, normalize_y=True, optimizer=None)
            t0, c0 = time.perf_counter(), time.process_time()
            g2.fit((Xa - m) / s, ya)
            out[name] = time.perf_counter() - t0
            out[name + "/cpu"] = time.process_time() - c0
        elif op["kind"] == "inverse":
            # The paper's inverse problem with SciPy on sklearn's predictions: SLSQP from
            # the same number of starts, min std s.t. mean = target, angle 30-80, accel bounds.
            target, inscoop = op["target"], op["inscoop"]
            lo, hi = np.array(op["lower"]), np.array(op["upper"])

            def pred(u):
                x = np.array([[lo[0] + u[0] * (hi[0] - lo[0]), lo[1] + u[1] * (hi[1] - lo[1]), inscoop]])
                mu, sd = gp.predict((x - m) / s, return_std=True)
                return mu[0], sd[0]

            t0, c0 = time.perf_counter(), time.process_time()
            best = None
            for k in range(op["starts"]):
                u0 = np.array([(k + 0.5) / op["starts"], 0.5])
                r = minimize(lambda u: pred(u)[1], u0, method="SLSQP", bounds=[(0, 1), (0, 1)],
                             constraints=[{"type": "eq", "fun": lambda u: pred(u)[0] - target}])
                if r.success and (best is None or r.fun < best.fun):
                    best = r
            out[name] = time.perf_counter() - t0
            out[name + "/cpu"] = time.process_time() - c0
    print(json.dumps(out))


if __name__ == "__main__":
    main()
