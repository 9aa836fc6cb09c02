#!/usr/bin/python3
"""Reference GP computations with scikit-learn for tests/gpr (run by Debian's /usr/bin/python3).

Reads a JSON request (argv[1]) and writes a JSON answer (argv[2]). It scales the data itself
(inputs: mean / population std; output: as the request says) and implements the mean
function and the heteroscedastic noise independently of the C++ code.

mode "fixed": fixed hyperparameters, optimizer=None; per-sample noise via alpha.
  returns mean, std (physical units, latent f without noise) and lml (scaled units).
mode "fit": fits C * RBF/Matern(ARD) + WhiteKernel with normalize_y=True and restarts;
  returns lml and the fitted kernel.
"""
import json
import sys

import numpy as np
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import RBF, ConstantKernel, Matern, WhiteKernel


def base_kernel(name, length_scales, bounds):
    if name == "se":
        return RBF(length_scale=length_scales, length_scale_bounds=bounds)
    return Matern(length_scale=length_scales, length_scale_bounds=bounds, nu=2.5)


def main():
    req = json.load(open(sys.argv[1]))
    X = np.array(req["X"], dtype=float)
    y = np.array(req["y"], dtype=float)
    Xt = np.array(req.get("X_test", []), dtype=float).reshape(-1, X.shape[1])
    xm, xs = X.mean(axis=0), X.std(axis=0)
    xs[xs == 0] = 1.0
    Xs, Xts = (X - xm) / xs, (Xt - xm) / xs
    out = {}
    if req["mode"] == "fixed":
        ell = np.array(req["length_scales"], dtype=float)
        kernel = ConstantKernel(req["signal_variance"], "fixed") * base_kernel(req["kernel"], ell, "fixed")
        slopes = np.array(req.get("noise_slopes", [0.0] * X.shape[1]), dtype=float)
        alpha = req["noise_variance"] * np.exp(Xs @ slopes)
        if req["mean"] == "zero":
            gp = GaussianProcessRegressor(kernel=kernel, alpha=alpha, optimizer=None, normalize_y=True)
            gp.fit(Xs, y)
            mean, std = gp.predict(Xts, return_std=True)
        else:  # sigmoid on scaled output y / std(y), no centring
            ysc = y.std() if y.std() > 0 else 1.0
            K, B, x0 = req["mean_parameters"]
            i = req["mean_input"]
            m = lambda Z: K / (1.0 + np.exp(-B * (Z[:, i] - x0)))
            gp = GaussianProcessRegressor(kernel=kernel, alpha=alpha, optimizer=None, normalize_y=False)
            gp.fit(Xs, y / ysc - m(Xs))
            mean, std = gp.predict(Xts, return_std=True)
            mean, std = (mean + m(Xts)) * ysc, std * ysc
        out = {"mean": mean.tolist(), "std": std.tolist(), "lml": float(gp.log_marginal_likelihood_value_)}
    else:
        d = X.shape[1]
        kernel = ConstantKernel(1.0, (1e-4, 1e4)) * base_kernel(req["kernel"], [1.0] * d, (1e-3, 1e3)) + \
            WhiteKernel(0.1, (1e-8, 1e2))
        gp = GaussianProcessRegressor(kernel=kernel, alpha=1e-10, normalize_y=True,
                                      n_restarts_optimizer=req["restarts"], random_state=0)
        gp.fit(Xs, y)
        out = {"lml": float(gp.log_marginal_likelihood_value_), "kernel": str(gp.kernel_)}
    json.dump(out, open(sys.argv[2], "w"))


if __name__ == "__main__":
    main()
