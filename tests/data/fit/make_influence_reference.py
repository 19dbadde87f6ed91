#!/usr/bin/env python3
"""Reference per-run diagnostics and Box-Cox analyses for tests/fit/diagnostics_test.cpp.

For every case of reference_fits.json (the fitted model's final terms, x and y), statsmodels'
OLSInfluence gives the leverages, internally and externally studentised residuals, Cook's
distances and DFFITS; fitted values and residuals come from the same OLS fit. The Box-Cox
analysis (positive responses only) refits the same terms on the geometric-mean-scaled
transform y(lambda) = (y^lambda - 1) / (lambda * gm^(lambda - 1)) (gm ln y at lambda = 0):
lambda minimising the residual SS over [-3, 3] (scipy minimize_scalar, bounded), and the
interval where SS(lambda) <= SS_min (1 + t^2_{(1+c)/2, df} / df) (brentq on each side).

Run with the Debian python (python3-statsmodels, python3-scipy):
    python3 tests/data/fit/make_influence_reference.py
It writes tests/data/fit/influence_reference.json.
"""
import json
import pathlib

import numpy as np
import scipy
import statsmodels
import statsmodels.api as sm
from scipy import optimize, stats
from statsmodels.stats.outliers_influence import OLSInfluence

HERE = pathlib.Path(__file__).resolve().parent


def term_powers(term, names):
    powers = [0] * len(names)
    if term == "Intercept":
        return powers
    for part in term.split("*"):
        name, _, exponent = part.partition("^")
        powers[names.index(name)] += int(exponent) if exponent else 1
    return powers


def model_matrix(x, terms, names):
    cols = []
    for term in terms:
        col = np.ones(x.shape[0])
        for i, p in enumerate(term_powers(term, names)):
            col = col * x[:, i] ** p
        cols.append(col)
    return np.column_stack(cols)


def box_cox(xm, y, confidence, lo=-3.0, hi=3.0):
    gm = np.exp(np.mean(np.log(y)))

    def transformed(lam):
        if lam == 0.0:
            return gm * np.log(y)
        return (y ** lam - 1.0) / (lam * gm ** (lam - 1.0))

    def ss(lam):
        return float(sm.OLS(transformed(lam), xm).fit().ssr)

    best = optimize.minimize_scalar(ss, bounds=(lo, hi), method="bounded",
                                    options={"xatol": 1e-12, "maxiter": 500})
    lam = float(best.x)
    df = xm.shape[0] - xm.shape[1]
    t = stats.t.ppf(0.5 * (1 + confidence), df)
    threshold = ss(lam) * (1 + t * t / df)
    f = lambda l: ss(l) - threshold
    ci_low = optimize.brentq(f, lo, lam, xtol=1e-13) if f(lo) > 0 else None
    ci_high = optimize.brentq(f, lam, hi, xtol=1e-13) if f(hi) > 0 else None
    return {"lambda": lam, "ci_low": ci_low, "ci_high": ci_high, "ss_min": ss(lam),
            "ss_threshold": threshold, "ss_at_1": ss(1.0), "geometric_mean": float(gm)}


def main():
    source = json.loads((HERE / "reference_fits.json").read_text())
    out = {"generator": "tests/data/fit/make_influence_reference.py",
           "statsmodels": statsmodels.__version__, "scipy": scipy.__version__,
           "numpy": np.__version__, "cases": []}
    for case in source["cases"]:
        names = case["factor_names"]
        terms = [c["term"] for c in case["coefficients"]]
        x = np.array(case["x"], dtype=float)
        y = np.array(case["y"], dtype=float)
        xm = model_matrix(x, terms, names)
        fit = sm.OLS(y, xm).fit()
        infl = OLSInfluence(fit)
        entry = {
            "name": case["name"], "terms": terms,
            "actual": y.tolist(),
            "predicted": fit.fittedvalues.tolist(),
            "residual": fit.resid.tolist(),
            "leverage": infl.hat_matrix_diag.tolist(),
            "studentized_internal": infl.resid_studentized_internal.tolist(),
            "studentized_external": infl.resid_studentized_external.tolist(),
            "cooks_distance": infl.cooks_distance[0].tolist(),
            "dffits": infl.dffits[0].tolist(),
        }
        if np.all(y > 0):
            entry["box_cox"] = box_cox(xm, y, case.get("confidence", 0.95))
        out["cases"].append(entry)
    (HERE / "influence_reference.json").write_text(json.dumps(out, indent=1) + "\n")


if __name__ == "__main__":
    main()
