#!/usr/bin/env python3
"""What sets the shape of the first compression: the hardness / first-cycle-work ratio.

Hardness H is the peak force of the first bite and W its work; H/W (1/mm) says how the force
rises along the stroke: late (convex, large H/W) or early and then flat (small H/W). The bond
strength scales H and W together, so no choice of the three bond factors moves H/W much
(experiments/paper/README.md, "The shape of the first bite"). This script scans one packing or
material key at fixed bond parameters on packings the campaigns never use, prints every
measured metric and H/W with its 95 % interval (Student t over the packings), and, for each row
of Table 1 of the chosen loading, the value of the key at which the scan's H/W meets the
measured ratio (linear between the two scan points that bracket it):

    python3 experiments/paper/shape_study.py --key pellet.solid_fraction \
        --values 0.50 0.53 0.56 0.60 [--campaign experiments/paper/campaign_plastic.toml] \
        [--stiffness 2.413e11 --stress 0.955e6 --radius-scale 0.986] [--seeds 8001 ...] \
        [--set bond.yield_ratio=0.1 ...] [--jobs 2] [--json out/shape_study.json]

PELLETCAL_PROGRAM selects the binary (default build/bin/pelletcal).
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
from rate_study import PROGRAM, simulation_config, t95  # noqa: E402

HERE = pathlib.Path(__file__).resolve().parent
# Table 1 column -> the simulated metric (docs/model.md §5.3-5.4).
METRICS = [("hardness_N", "hardness_N", "N"), ("chewiness_mJ", "area1_mJ", "mJ"),
           ("elasticity_mm", "springiness_mm", "mm"), ("tackiness_N", "gumminess_N", "N")]


def mean_ci(values):
    mean = statistics.mean(values)
    half = t95(len(values) - 1) * statistics.stdev(values) / math.sqrt(len(values)) if len(values) > 1 else math.nan
    return mean, half


def run_one(config, seed, key, value, fixed):
    command = [str(PROGRAM), "simulate", "--config", config, "--format", "json", "-q",
               "--set", f"pellet.seed={seed}", "--set", f"{key}={value!r}"]
    for override in fixed:
        command += ["--set", override]
    r = subprocess.run(command, capture_output=True, text=True)
    if r.returncode != 0:
        return None, r.stderr.strip().splitlines()[-1] if r.stderr.strip() else f"exit {r.returncode}"
    return json.loads(r.stdout), None


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--campaign", default=str(HERE / "campaign_plastic.toml"))
    parser.add_argument("--stiffness", type=float, default=2.413e11, help="k_n, N/m^3")
    parser.add_argument("--stress", type=float, default=0.955e6, help="sigma_c, Pa")
    parser.add_argument("--radius-scale", type=float, default=0.986, help="lambda_B")
    parser.add_argument("--key", default="pellet.solid_fraction", help="the simulate key to scan")
    parser.add_argument("--values", type=float, nargs="+", default=[0.50, 0.53, 0.56, 0.60])
    parser.add_argument("--seeds", type=int, nargs="+", default=[8001, 8002, 8003, 8004])
    parser.add_argument("--set", dest="fixed", action="append", default=[], metavar="KEY=VALUE",
                        help="a further simulate override held fixed over the scan (repeatable)")
    parser.add_argument("--loading", default="axial", choices=["axial", "radial"])
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--json", help="write every run's metrics here")
    args = parser.parse_args()
    config = simulation_config(args.campaign, args.stiffness, args.stress, args.radius_scale)
    with open(HERE / "table1_tpa_measured.csv", newline="") as f:
        rows = [r for r in csv.DictReader(f) if r["loading"] == args.loading]

    print(f"{args.key} scan, {args.loading}; k_n {args.stiffness:.4g} N/m^3, sigma_c {args.stress / 1e6:.4g} MPa, "
          f"lambda_B {args.radius_scale:.4g}; {' '.join(args.fixed) or 'no further overrides'}; "
          f"packings {args.seeds}; mean [95 % CI]")
    record = {"key": args.key, "fixed": args.fixed, "seeds": args.seeds, "program": str(PROGRAM), "campaign": args.campaign,
              "bond": {"stiffness_n_m3": args.stiffness, "critical_stress_pa": args.stress,
                       "radius_scale": args.radius_scale}, "points": []}
    with concurrent.futures.ThreadPoolExecutor(max_workers=args.jobs) as pool:
        futures = [(v, [pool.submit(run_one, config, s, args.key, v, args.fixed) for s in args.seeds]) for v in args.values]
        for value, runs in futures:
            results = [f.result() for f in runs]
            for (_, err), seed in zip(results, args.seeds):
                if err:
                    print(f"  {args.key} = {value:g}, seed {seed}: {err}")
            ok = [(seed, j) for (j, _), seed in zip(results, args.seeds) if j is not None]
            if len(ok) < 2:
                continue
            point = {"value": value, "runs": [{"seed": s, "tpa": j["tpa"], "quasi_static_pass": j["quasi_static"]["pass"],
                                               "solid_fraction": j["solid_fraction"],
                                               "bonds_per_particle": j["mean_bonds_per_particle"],
                                               "bonds_broken_fraction": 1.0 - j["bonds_final"] / j["bonds_initial"]}
                                              for s, j in ok], "summary": {}}
            line = [f"{args.key} = {value:g}:"]
            for _, key, unit in METRICS:
                m, h = mean_ci([j["tpa"][key] for _, j in ok])
                point["summary"][key] = {"mean": m, "ci95_half": h}
                line.append(f"{key} {m:.3g} [{m - h:.3g}, {m + h:.3g}] {unit}")
            m, h = mean_ci([j["tpa"]["hardness_N"] / j["tpa"]["area1_mJ"] for _, j in ok])
            point["summary"]["hardness_per_work_1_mm"] = {"mean": m, "ci95_half": h}
            passed = sum(j["quasi_static"]["pass"] for _, j in ok)
            broken = statistics.mean(1.0 - j["bonds_final"] / j["bonds_initial"] for _, j in ok)
            # A peak that is a fracture (the force falls after it) rather than the end of the stroke.
            fractured = sum(j["tpa"].get("fracturability_N") == j["tpa"]["hardness_N"] for _, j in ok)
            line.append(f"H/W {m:.3f} [{m - h:.3f}, {m + h:.3f}] 1/mm; quasi-static {passed}/{len(ok)}; "
                        f"bonds broken {100 * broken:.1f} %; peak is a fracture in {fractured}/{len(ok)}")
            print("\n    ".join(line), flush=True)
            record["points"].append(point)

    scan = sorted((p["value"], p["summary"]["hardness_per_work_1_mm"]["mean"]) for p in record["points"])
    record["matches"] = []
    print(f"\n{args.key} at which the scan's H/W meets Table 1 ({args.loading}):")
    for row in rows:
        target = float(row["hardness_N"]) / float(row["chewiness_mJ"])
        found = None
        for (x0, r0), (x1, r1) in zip(scan, scan[1:]):
            if (r0 - target) * (r1 - target) <= 0 and r0 != r1:
                found = x0 + (target - r0) * (x1 - x0) / (r1 - r0)
                break
        text = f"{found:.3f}" if found is not None else "outside the scanned range"
        print(f"  {row['moisture_pct']:>2} %: measured H/W {target:.3f} 1/mm -> {args.key} {text}")
        record["matches"].append({"moisture_pct": float(row["moisture_pct"]), "measured_hardness_per_work_1_mm": target,
                                  "value": found})
    if args.json:
        path = pathlib.Path(args.json)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(path.suffix + ".tmp")
        tmp.write_text(json.dumps(record, indent=1))
        tmp.replace(path)


if __name__ == "__main__":
    main()
