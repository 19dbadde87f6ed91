#!/usr/bin/env python3
"""Elastic and elastic-perfectly-plastic bonds against all four measured TPA metrics.

Re-simulates one moisture content's calibration (default: the paper campaign's 8 % result)
with elastic bonds and with yielding bonds (docs/model.md §2.13) at a few bond stiffnesses
and yield stresses, on packings the campaign never used, and prints for each variant the
mean of every measured metric with its 95 % confidence interval (Student t over the
packings) next to Table 1's axial row:

    python3 experiments/paper/plastic_bond_study.py [--moisture 8] [--seeds 3001 3002 3003 3004]
        [--jobs 2] [--json out/plastic_bond_study_m8.json]

The campaign's [simulation] table (experiments/paper/campaign.toml) sets the loading;
PELLETCAL_PROGRAM selects the binary (default build/bin/pelletcal). This is a scan of the
model family, not a calibration: it shows which physics can reach all four numbers.
"""
import argparse
import concurrent.futures
import csv
import json
import math
import pathlib
import statistics
import subprocess
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from rate_study import PROGRAM, simulation_config  # noqa: E402

HERE = pathlib.Path(__file__).resolve().parent

# Table 1 column -> the simulated metric it is compared with (docs/model.md §5.3-5.4).
METRICS = [("hardness_N", "hardness_N", "N"), ("chewiness_mJ", "area1_mJ", "mJ"),
           ("elasticity_mm", "springiness_mm", "mm"), ("tackiness_N", "gumminess_N", "N")]


def t_quantile_975(dof):
    """Two-sided 95 % Student t quantile (table for small dof, normal limit beyond)."""
    table = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776, 5: 2.571, 6: 2.447, 7: 2.365, 8: 2.306,
             9: 2.262, 10: 2.228, 12: 2.179, 15: 2.131, 20: 2.086, 30: 2.042}
    if dof in table:
        return table[dof]
    smaller = [d for d in table if d < dof]
    return table[max(smaller)] if smaller else 1.96


def measured_row(moisture):
    with open(HERE / "table1_tpa_measured.csv", newline="") as f:
        for row in csv.DictReader(f):
            if row["loading"] == "axial" and float(row["moisture_pct"]) == moisture:
                return {k: float(v) for k, v in row.items() if k != "loading"}
    raise SystemExit(f"plastic_bond_study: no axial row for moisture {moisture} % in table1_tpa_measured.csv")


def run_one(config, seed, extra):
    r = subprocess.run([str(PROGRAM), "simulate", "--config", config, "--format", "json", "-q",
                        "--set", f"pellet.seed={seed}"] + extra, capture_output=True, text=True)
    if r.returncode != 0:
        return None, r.stderr.strip()
    return json.loads(r.stdout), None


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--campaign", default=str(HERE / "campaign.toml"))
    parser.add_argument("--moisture", type=float, default=8.0)
    parser.add_argument("--stiffness", type=float, default=1.742702361001565e9, help="elastic calibration's k_n, N/m^3")
    parser.add_argument("--stress", type=float, default=910820.1220014693, help="sigma_c, Pa")
    parser.add_argument("--radius-scale", type=float, default=1.0681121950336034, help="lambda_B")
    parser.add_argument("--seeds", type=int, nargs="+", default=[3001, 3002, 3003, 3004])
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--gravity", type=float, default=9.81, help="m/s^2 (the campaign runs without)")
    parser.add_argument("--json", help="write every run's metrics here")
    args = parser.parse_args()
    config = simulation_config(args.campaign, args.stiffness, args.stress, args.radius_scale)
    measured = measured_row(args.moisture)

    def variant(kn, yield_pa):
        # Gravity holds the crushed pellet on the bottom plate during the wait; without it a
        # pellet that keeps a little momentum drifts and turns, and the second compression
        # meets it early (a springiness of about 1.2 mm from a pellet that recovered 0.07 mm).
        extra = ["--set", f"numerics.gravity_m_s2={args.gravity!r}",
                 "--set", f"calibration.bond_stiffness_n_m3={kn!r}"]
        if yield_pa:
            extra += ["--set", f"bond.yield_stress_pa={yield_pa!r}"]
        return extra

    variants = {"elastic bonds (the calibration)": variant(args.stiffness, 0.0)}
    for factor in (100.0, 300.0):
        for yield_pa in (1.5e5, 1.7e5):
            variants[f"plastic: k_n x {factor:g}, sigma_y {yield_pa / 1e3:g} kPa"] = variant(factor * args.stiffness, yield_pa)

    print(f"moisture {args.moisture:g} %, axial; packings {args.seeds}; sigma_c {args.stress / 1e6:.3f} MPa, "
          f"lambda_B {args.radius_scale:.3f}; gravity {args.gravity:g} m/s^2; mean [95 % CI] over the packings, "
          "delta against Table 1")
    print("measured: " + "  ".join(f"{col} {measured[col]:.2f} (sd {measured[col.split('_')[0] + '_sd']:.2f})"
                                   for col, _, _ in METRICS))
    record = {"moisture_pct": args.moisture, "seeds": args.seeds, "gravity_m_s2": args.gravity,
              "program": str(PROGRAM), "measured": measured, "variants": {}}
    with concurrent.futures.ThreadPoolExecutor(max_workers=args.jobs) as pool:
        futures = {name: [pool.submit(run_one, config, s, extra) for s in args.seeds]
                   for name, extra in variants.items()}
        for name, runs in futures.items():
            results = [f.result() for f in runs]
            ok = [j for j, _ in results if j is not None]
            for j, err in results:
                if err:
                    print(f"  {name}: a run failed: {err}")
            if not ok:
                continue
            line = [f"{name}:"]
            entry = {"runs": [], "summary": {}}
            for seed, (j, _) in zip(args.seeds, results):
                if j is None:
                    continue
                entry["runs"].append({"seed": seed, "tpa": j["tpa"], "quasi_static_pass": j["quasi_static"]["pass"],
                                      "bonds_broken_fraction": 1.0 - j["bonds_final"] / j["bonds_initial"],
                                      "wall_s": j["wall_s"], "steps": j["steps"]})
            for col, key, unit in METRICS:
                values = [j["tpa"][key] for j in ok]
                mean = statistics.mean(values)
                half = (t_quantile_975(len(values) - 1) * statistics.stdev(values) / math.sqrt(len(values))
                        if len(values) > 1 else float("nan"))
                delta = 100.0 * (mean - measured[col]) / measured[col]
                line.append(f"{key} {mean:.3f} [{mean - half:.3f}, {mean + half:.3f}] {unit} ({delta:+.0f} %)")
                entry["summary"][key] = {"mean": mean, "ci95_half": half, "delta_pct": delta}
            passed = sum(j["quasi_static"]["pass"] for j in ok)
            broken = statistics.mean(1.0 - j["bonds_final"] / j["bonds_initial"] for j in ok)
            wall = statistics.median(j["wall_s"] for j in ok)
            line.append(f"bonds broken {100 * broken:.0f} %, quasi-static {passed}/{len(ok)}, median {wall:.0f} s per run")
            print("\n    ".join(line))
            record["variants"][name] = entry
    if args.json:
        pathlib.Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        tmp = pathlib.Path(args.json + ".tmp")
        tmp.write_text(json.dumps(record, indent=1))
        tmp.replace(args.json)


if __name__ == "__main__":
    main()
