#!/usr/bin/env python3
"""Reproduces the paper's Equations (10)-(11) and Tables 5-6 through the pelletcal CLI.

Runs `pelletcal anova` and `pelletcal optimize` on the paper's Table 4 and prints, for each
printed number, the paper's value beside the computed one (Markdown). Usage:

    python3 experiments/paper/reproduce.py [--pelletcal build/bin/pelletcal] [-o results.md]

Coding (docs/model.md §0.3, I8): Table 4 prints the axial level as +-2, but Equation (10)
and Table 5/6 hardness, elasticity and tackiness are reproduced only with the axial runs
coded +-1.682; Equation (11) and Table 6 chewiness with +-2. Both are run here.
"""
import argparse
import csv
import json
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
TABLE4 = os.path.join(HERE, "table4_doe_10pct.csv")
RESPONSES = ["hardness_N", "elasticity_mm", "tackiness_N", "chewiness_mJ"]


def read_csv(path):
    with open(path) as f:
        return list(csv.DictReader(line for line in f if not line.startswith("#")))


def run(pelletcal, args):
    out = subprocess.run([pelletcal] + args, capture_output=True, text=True)
    if out.returncode not in (0, 3):
        sys.exit(f"pelletcal {' '.join(args)} failed: {out.stderr.strip()}")
    return json.loads(out.stdout)


def anova(pelletcal, response, axial):
    args = ["anova", TABLE4, "--factors", "X1,X2,X3", "--response", response, "--format", "json"]
    if axial != 2:
        args += ["--recode-axial", f"2={axial}"]
    return run(pelletcal, args)


def fmt(v, digits=4):
    return "–" if v is None else f"{v:.{digits}g}"


def rel(a, b):
    if a is None or b is None or b == 0:
        return "–"
    return f"{100 * abs(a - b) / abs(b):.2g} %"


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--pelletcal", default=os.path.join(ROOT, "build", "bin", "pelletcal"))
    parser.add_argument("-o", "--output")
    a = parser.parse_args()
    lines = []
    w = lines.append
    paper_eq = {r["response"]: r for r in read_csv(os.path.join(HERE, "paper_equations.csv"))}
    paper_anova = read_csv(os.path.join(HERE, "paper_anova_tables5_6.csv"))

    w("## Equations (10) and (11): coefficients in coded factors\n")
    for response, axial in (("hardness_N", 1.682), ("chewiness_mJ", 2)):
        report = anova(a.pelletcal, response, axial)
        w(f"### {response} (axial runs coded ±{axial})\n")
        w("| term | paper | pelletcal | difference |")
        w("|---|---:|---:|---:|")
        for term, printed in paper_eq[response].items():
            if term == "response":
                continue
            computed = report["coefficients"][term]
            w(f"| {term} | {printed} | {computed:.5g} | {abs(computed - float(printed)):.2g} |")
        w("")

    w("## Tables 5 and 6: ANOVA (partial sums of squares)\n")
    for response in RESPONSES:
        axial = 2 if response == "chewiness_mJ" else 1.682
        report = anova(a.pelletcal, response, axial)
        rows = {r["source"]: r for r in report["anova"]}
        w(f"### {response} (axial ±{axial})\n")
        w("| source | SS paper | SS pelletcal | F paper | F pelletcal | p paper | p pelletcal |")
        w("|---|---:|---:|---:|---:|---:|---:|")
        for p in paper_anova:
            if p["response"] != response:
                continue
            c = rows[p["source"]]
            w(f"| {p['source']} | {p['ss']} | {fmt(c['ss'])} | {p['f']} | {fmt(c['f'], 3)} | {p['p']} | {fmt(c['p'], 3)} |")
        for source in ("Residual", "Lack of Fit", "Pure Error", "Cor Total"):
            c = rows[source]
            w(f"| {source} | – | {fmt(c['ss'])} | – | {fmt(c['f'], 3)} | – | {fmt(c['p'], 3)} |")
        f = report["fit"]
        w("")
        w(f"R² {f['r2']:.4f}, adjusted R² {f['adj_r2']:.4f}, predicted R² {f['pred_r2']:.4f}, "
          f"PRESS {f['press']:.4g}, adequate precision {f['adeq_precision']:.4g}, "
          f"std. dev. {f['std_dev']:.4g}, C.V. {f['cv_percent']:.4g} % (not printed in the paper)\n")

    w("## Optimum for the 10 % targets (14.02 N, 13.41 mJ) on Equations (10)-(11)\n")
    # The paper searched its printed Equations (10) and (11) in the cube [-2, 2]^3.
    opt = run(a.pelletcal, ["optimize", "--model-file", os.path.join(HERE, "eq10_hardness.json"),
                            "--model-file", os.path.join(HERE, "eq11_chewiness.json"), "--alpha", "2",
                            "--target", "hardness_N=14.02", "--target", "chewiness_mJ=13.41", "--format", "json"])
    x = opt["x"]
    w("| | X1 | X2 | X3 | hardness (N) | chewiness (mJ) |")
    w("|---|---:|---:|---:|---:|---:|")
    w("| paper | 1.65 | −0.89 | −0.35 | 14.79 (simulated) | 13.75 (simulated) |")
    w(f"| pelletcal, chosen | {x['X1']:.3f} | {x['X2']:.3f} | {x['X3']:.3f} | "
      f"{opt['predicted']['hardness_N']:.3f} | {opt['predicted']['chewiness_mJ']:.3f} |")
    for i, alt in enumerate(opt["alternatives"][:6]):
        ax = alt["x"]
        w(f"| alternative {i + 1} | {ax['X1']:.3f} | {ax['X2']:.3f} | {ax['X3']:.3f} | "
          f"{alt['predicted']['hardness_N']:.3f} | {alt['predicted']['chewiness_mJ']:.3f} |")
    w("")
    w(f"Status: {opt['status']}; {opt['selection_rule']}\n")
    text = "\n".join(lines) + "\n"
    if a.output:
        tmp = a.output + ".tmp"
        with open(tmp, "w") as f:
            f.write(text)
        os.replace(tmp, a.output)
    print(text)


if __name__ == "__main__":
    main()
