#!/usr/bin/env python3
"""Reference values for the response-surface tests in tests/fit.

Every number here comes from statsmodels (OLS, anova_lm, variance_inflation_factor) or from
plain numpy refits, never from the C++ code: coefficients, standard errors, intervals and t
tests from statsmodels OLS; partial (Type III) sums of squares from anova_lm(typ=3), checked
against drop-one refits; lack of fit against the cell-means model (one mean per distinct
design point) with anova_lm(full, cell_means); PRESS from N leave-one-out refits; adequate
precision from the mean prediction variance of statsmodels' get_prediction.

Run from anywhere with the Debian python (python3-statsmodels, python3-pandas):
    python3 tests/data/fit/make_reference.py
It rewrites tests/data/fit/reference_fits.json. Keep the script and the data together.
"""
import itertools
import json
import pathlib

import numpy as np
import pandas as pd
import statsmodels
import statsmodels.formula.api as smf
from statsmodels.stats.anova import anova_lm
from statsmodels.stats.outliers_influence import variance_inflation_factor

HERE = pathlib.Path(__file__).resolve().parent
PAPER_CSV = HERE / "doe_10pct_paper_table4.csv"
OUTPUT = HERE / "reference_fits.json"
PAPER_RESPONSES = ["hardness_N", "elasticity_mm", "tackiness_N", "chewiness_mJ"]


# ---------------------------------------------------------------------------------------
# Model terms in Design-Expert order: intercept, linear, interactions (i < j), squares.
def model_terms(k, order):
    terms = [tuple([0] * k)]
    for i in range(k):
        p = [0] * k
        p[i] = 1
        terms.append(tuple(p))
    if order == "linear":
        return terms
    for i, j in itertools.combinations(range(k), 2):
        p = [0] * k
        p[i] = p[j] = 1
        terms.append(tuple(p))
    if order == "2fi":
        return terms
    for i in range(k):
        p = [0] * k
        p[i] = 2
        terms.append(tuple(p))
    return terms


def term_name(powers, names):
    if sum(powers) == 0:
        return "Intercept"
    parts = []
    for name, p in zip(names, powers):
        if p == 1:
            parts.append(name)
        elif p > 1:
            parts.append(f"{name}^{p}")
    return "*".join(parts)


def patsy_expr(powers, names):
    factors = [n for n, p in zip(names, powers) if p == 1]
    squares = [n for n, p in zip(names, powers) if p == 2]
    if squares:
        return f"I({squares[0]}**2)"
    return ":".join(factors)


def monomial_column(x, powers):
    col = np.ones(x.shape[0])
    for i, p in enumerate(powers):
        col = col * x[:, i] ** p
    return col


def contains(big, small):
    return all(b >= s for b, s in zip(big, small))


def null_if_nan(v):
    v = float(v)
    return None if not np.isfinite(v) else v


# ---------------------------------------------------------------------------------------
def fit_ols(x, y, names, terms):
    frame = pd.DataFrame(x, columns=names)
    frame["y"] = y
    rhs = " + ".join(patsy_expr(t, names) for t in terms if sum(t) > 0) or "1"
    res = smf.ols("y ~ " + rhs, data=frame).fit()
    # Map our columns onto patsy's (patsy sorts terms its own way) by their values.
    exog = np.asarray(res.model.exog)
    order = []
    for t in terms:
        col = monomial_column(x, t)
        hits = [j for j in range(exog.shape[1]) if np.array_equal(exog[:, j], col)]
        assert len(hits) == 1, (t, hits)
        order.append(hits[0])
    return res, frame, order


def analyse(case_name, x, y, names, response, order, *, terms=None, confidence=0.95,
            description="", extra=None):
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    n, k = x.shape
    terms = terms if terms is not None else model_terms(k, order)
    p = len(terms)
    res, frame, col = fit_ols(x, y, names, terms)
    exog = np.asarray(res.model.exog)
    exog_names = res.model.exog_names
    assert np.linalg.matrix_rank(exog) == p

    params = np.asarray(res.params)[col]
    bse = np.asarray(res.bse)[col]
    ci = np.asarray(res.conf_int(alpha=1.0 - confidence))[col]
    tval = np.asarray(res.tvalues)[col]
    pval = np.asarray(res.pvalues)[col]

    coefficients = []
    for i, t in enumerate(terms):
        vif = None
        if sum(t) > 0:
            vif = float(variance_inflation_factor(exog, col[i]))
        coefficients.append({
            "term": term_name(t, names), "estimate": float(params[i]),
            "std_error": float(bse[i]), "ci_low": float(ci[i, 0]), "ci_high": float(ci[i, 1]),
            "t": float(tval[i]), "p": float(pval[i]), "vif": vif})

    mse = float(res.mse_resid)
    df_e = int(round(res.df_resid))
    anova = [{"source": "Model", "ss": float(res.ess), "df": int(round(res.df_model)),
              "ms": float(res.ess / res.df_model), "f": float(res.fvalue),
              "p": float(res.f_pvalue)}]
    type3 = anova_lm(res, typ=3)
    for i, t in enumerate(terms):
        if sum(t) == 0:
            continue
        row = type3.loc[exog_names[col[i]]]
        # Independent check: partial SS = SSE(model without the term) - SSE(full model).
        reduced = np.delete(exog, col[i], axis=1)
        beta_r = np.linalg.lstsq(reduced, y, rcond=None)[0]
        sse_r = float(np.sum((y - reduced @ beta_r) ** 2))
        assert abs((sse_r - res.ssr) - row["sum_sq"]) <= 1e-8 * max(row["sum_sq"], 1e-12 * res.centered_tss), case_name
        anova.append({"source": term_name(t, names), "ss": float(row["sum_sq"]),
                      "df": int(round(row["df"])), "ms": float(row["sum_sq"] / row["df"]),
                      "f": float(row["F"]), "p": float(row["PR(>F)"])})
    anova.append({"source": "Residual", "ss": float(res.ssr), "df": df_e, "ms": mse,
                  "f": None, "p": None})

    # Pure error: the cell-means model, one mean per distinct design point.
    _, groups = np.unique(np.round(x, 9), axis=0, return_inverse=True)
    groups = groups.ravel()
    distinct = int(groups.max()) + 1
    lack_of_fit = None
    if n - distinct > 0:
        cells = pd.DataFrame({"y": y, "cell": groups})
        cell_res = smf.ols("y ~ C(cell)", data=cells).fit()
        cmp = anova_lm(res, cell_res)
        df_lof = int(round(cmp["df_diff"].iloc[1]))
        assert df_lof == distinct - p
        ss_lof = float(cmp["ss_diff"].iloc[1])
        anova.append({"source": "Lack of Fit", "ss": ss_lof, "df": df_lof,
                      "ms": ss_lof / df_lof, "f": float(cmp["F"].iloc[1]),
                      "p": float(cmp["Pr(>F)"].iloc[1])})
        anova.append({"source": "Pure Error", "ss": float(cell_res.ssr),
                      "df": int(round(cell_res.df_resid)), "ms": float(cell_res.mse_resid),
                      "f": None, "p": None})
        lack_of_fit = {"distinct_points": distinct}
    anova.append({"source": "Cor Total", "ss": float(res.centered_tss), "df": n - 1,
                  "ms": None, "f": None, "p": None})

    # PRESS by refitting without each run in turn.
    press = 0.0
    for i in range(n):
        keep = np.arange(n) != i
        beta_i = np.linalg.lstsq(exog[keep], y[keep], rcond=None)[0]
        press += float((y[i] - exog[i] @ beta_i) ** 2)
    # Adequate precision: range of predictions over the root mean prediction variance.
    pred = res.get_prediction()
    mean_var = float(np.mean(np.asarray(pred.se_mean) ** 2))
    fitted = np.asarray(res.fittedvalues)
    statistics = {
        "std_dev": float(np.sqrt(mse)), "mean": float(np.mean(y)),
        "cv_percent": float(100.0 * np.sqrt(mse) / np.mean(y)),
        "r2": float(res.rsquared), "adj_r2": float(res.rsquared_adj),
        "pred_r2": float(1.0 - press / res.centered_tss), "press": press,
        "adeq_precision": float((fitted.max() - fitted.min()) / np.sqrt(mean_var)),
    }
    case = {
        "name": case_name, "description": description, "factor_names": list(names),
        "response": response, "order": order, "confidence": confidence,
        "backward_elimination": False, "elimination_p": 0.1, "removed_terms": [],
        "x": x.tolist(), "y": y.tolist(), "coefficients": coefficients, "anova": anova,
        "statistics": statistics, "fitted": fitted.tolist(),
    }
    if extra:
        case.update(extra)
    return case


def backward_elimination(case_name, x, y, names, alpha, description):
    """Hierarchical backward elimination on the full quadratic, by statsmodels p-values."""
    x = np.asarray(x, dtype=float)
    k = x.shape[1]
    terms = model_terms(k, "quadratic")
    removed = []
    while len(terms) > 1:
        res, _, col = fit_ols(x, y, names, terms)
        pvals = np.asarray(res.pvalues)[col]
        candidates = [i for i, t in enumerate(terms) if sum(t) > 0 and
                      not any(o != t and contains(o, t) for o in terms)]
        worst = max(candidates, key=lambda i: pvals[i])
        if pvals[worst] <= alpha:
            break
        removed.append(term_name(terms[worst], names))
        terms = [t for i, t in enumerate(terms) if i != worst]
    return analyse(case_name, x, y, names, "y", "quadratic", terms=terms,
                   description=description,
                   extra={"backward_elimination": True, "elimination_p": alpha,
                          "removed_terms": removed})


# ---------------------------------------------------------------------------------------
# Designs.
def ccd(k, alpha, centres, factorial_replicates=1):
    pts = []
    for _ in range(factorial_replicates):
        pts += [list(p) for p in itertools.product([1.0, -1.0], repeat=k)]
    for i in range(k):
        for s in (alpha, -alpha):
            p = [0.0] * k
            p[i] = s
            pts.append(p)
    pts += [[0.0] * k for _ in range(centres)]
    return np.array(pts)


def true_response(x, coef_by_powers):
    y = np.zeros(x.shape[0])
    for powers, c in coef_by_powers.items():
        y += c * monomial_column(x, powers)
    return y


def main():
    cases = []

    paper = pd.read_csv(PAPER_CSV)
    coded = paper[["X1", "X2", "X3"]].to_numpy(dtype=float)
    for alpha, tag in ((1.682, "a1682"), (2.0, "a2")):
        x = np.where(np.abs(coded) == 2.0, np.sign(coded) * alpha, coded)
        for response in PAPER_RESPONSES:
            cases.append(analyse(
                f"paper_table4_{tag}_{response}", x, paper[response].to_numpy(float),
                ["X1", "X2", "X3"], response, "quadratic",
                description=f"Paper Table 4 (10 % moisture), axial runs coded +-{alpha}",
                extra={"paper_axial": alpha}))

    rng = np.random.default_rng(20240611)

    # k = 2 rotatable CCD, factorial points run twice: pure error from non-centre replicates.
    x = ccd(2, np.sqrt(2.0), centres=3, factorial_replicates=2)
    y = true_response(x, {(0, 0): 10.0, (1, 0): 2.0, (0, 1): -1.5, (1, 1): 0.8,
                          (2, 0): -1.2, (0, 2): 0.5, (3, 0): 0.3})
    y = y + rng.normal(0.0, 0.4, size=len(y))
    cases.append(analyse("ccd_k2_replicated_factorial_quadratic", x, y, ["A", "B"], "y",
                         "quadratic", confidence=0.90,
                         description="k=2 rotatable CCD, factorial points duplicated, 3 centres, 90 % CIs"))

    # k = 4 rotatable CCD (alpha 2, 6 centres), fitted with all three model orders.
    x = ccd(4, 2.0, centres=6)
    truth = {(0, 0, 0, 0): 50.0, (1, 0, 0, 0): 4.0, (0, 1, 0, 0): -2.5, (0, 0, 1, 0): 1.0,
             (0, 0, 0, 1): 0.6, (1, 1, 0, 0): 1.1, (0, 1, 0, 1): -0.7, (2, 0, 0, 0): -1.4,
             (0, 0, 2, 0): 0.9}
    y = true_response(x, truth) + rng.normal(0.0, 1.0, size=len(x))
    names4 = ["X1", "X2", "X3", "X4"]
    for order in ("linear", "2fi", "quadratic"):
        cases.append(analyse(f"ccd_k4_{order}", x, y, names4, "y", order,
                             description=f"k=4 rotatable CCD, 6 centres, {order} model"))

    # Face-centred k = 3 design with a single centre run: no replicates, no lack-of-fit rows.
    x = ccd(3, 1.0, centres=1)
    truth = {(0, 0, 0): 5.0, (1, 0, 0): 1.5, (0, 1, 0): 0.7, (0, 0, 1): -0.4,
             (1, 0, 1): 0.5, (0, 2, 0): 0.8}
    y = true_response(x, truth) + rng.normal(0.0, 0.2, size=len(x))
    for order in ("2fi", "quadratic"):
        cases.append(analyse(f"face_centred_k3_{order}", x, y, ["A", "B", "C"], "y", order,
                             confidence=0.99,
                             description=f"face-centred k=3, one centre run, {order} model, 99 % CIs"))

    # Backward elimination on a k = 3 rotatable CCD: B has no linear effect but B^2 does,
    # so hierarchy must keep B in the reduced model.
    x = ccd(3, 1.682, centres=6)
    truth = {(0, 0, 0): 20.0, (1, 0, 0): 3.0, (0, 0, 1): -2.0, (1, 0, 1): 1.5,
             (0, 2, 0): 2.5}
    y = true_response(x, truth) + rng.normal(0.0, 0.5, size=len(x))
    cases.append(backward_elimination("ccd_k3_backward_elimination", x, y, ["A", "B", "C"],
                                      0.1, "k=3 CCD, backward elimination at p > 0.1"))
    assert "B" not in cases[-1]["removed_terms"]

    OUTPUT.write_text(json.dumps({
        "generator": "tests/data/fit/make_reference.py",
        "statsmodels": statsmodels.__version__, "numpy": np.__version__,
        "cases": cases}, indent=1) + "\n")
    print(f"wrote {len(cases)} cases to {OUTPUT}")


if __name__ == "__main__":
    main()
