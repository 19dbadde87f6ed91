#!/usr/bin/env python3
"""Packing scatter of the sample pellet and the effect of mass scaling, measured.

The paper campaign (campaign.toml) runs every simulation with mass scaling 100 and verifies
with 30 replicate pellets. This script shows why both are sound, on the same pellet
(pellet.toml, with the bond parameters given below):

  * each packing seed is simulated at mass scaling 1 (true density) and 100; the paired
    differences show what mass scaling changes for one and the same packing;
  * the spread over seeds is the packing scatter that the verification must average out.

    python3 experiments/paper/scatter_and_mass_scaling.py --seeds 8 --jobs 2

Prints one line per seed and a summary. Needs build/bin/pelletcal.
"""
import argparse
import concurrent.futures
import json
import pathlib
import statistics
import subprocess
import sys

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parent.parent
PROGRAM = ROOT / "build" / "bin" / "pelletcal"


def simulate(seed, mass_scaling, args):
    command = [str(PROGRAM), "simulate", "--config", str(HERE / "pellet.toml"), "--format", "json",
               "--set", f"calibration.bond_stiffness_n_m3={args.stiffness}",
               "--set", f"calibration.critical_stress_kpa={args.stress_kpa}",
               "--set", f"calibration.bond_radius_scale={args.radius_scale}",
               "--set", f"tpa.plate_speed_mm_s={args.speed}",
               "--set", f"numerics.mass_scaling={mass_scaling}",
               "--set", f"pellet.seed={seed}"]
    out = subprocess.run(command, check=True, capture_output=True, text=True).stdout
    run = json.loads(out)
    return {"hardness_N": run["tpa"]["hardness_N"], "work_mJ": run["tpa"]["work_first_compression_mJ"],
            "wall_s": run["wall_s"], "kinetic_to_work": run["quasi_static"]["kinetic_to_work_ratio"]}


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--seeds", type=int, default=8)
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--stiffness", default="2.0e9", help="bond stiffness, N/m^3")
    p.add_argument("--stress-kpa", default="750", help="critical stress, kPa")
    p.add_argument("--radius-scale", default="1.1")
    p.add_argument("--speed", default="50", help="plate speed, mm/s")
    args = p.parse_args()
    if not PROGRAM.exists():
        sys.exit(f"{PROGRAM}: not built (run scripts/build.sh)")
    seeds = range(1, args.seeds + 1)
    with concurrent.futures.ThreadPoolExecutor(args.jobs) as pool:
        jobs = {(s, m): pool.submit(simulate, s, m, args) for s in seeds for m in (1, 100)}
        runs = {k: f.result() for k, f in jobs.items()}

    print("seed  hardness_N(ms=1)  hardness_N(ms=100)  work_mJ(ms=1)  work_mJ(ms=100)  wall_s(ms=1)  wall_s(ms=100)")
    for s in seeds:
        a, b = runs[(s, 1)], runs[(s, 100)]
        print(f"{s:4d}  {a['hardness_N']:16.3f}  {b['hardness_N']:18.3f}  {a['work_mJ']:13.3f}  {b['work_mJ']:15.3f}"
              f"  {a['wall_s']:12.1f}  {b['wall_s']:14.1f}")

    def summary(metric):
        for m in (1, 100):
            v = [runs[(s, m)][metric] for s in seeds]
            mean = statistics.mean(v)
            cv = statistics.stdev(v) / mean * 100 if len(v) > 1 else float("nan")
            print(f"  {metric} at mass scaling {m:3d}: mean {mean:.3f}, scatter between packings (CV) {cv:.1f} %")
        d = [abs(runs[(s, 100)][metric] / runs[(s, 1)][metric] - 1) * 100 for s in seeds]
        print(f"  {metric}: same packing, mass scaling 100 vs 1: median |difference| {statistics.median(d):.1f} %,"
              f" largest {max(d):.1f} %")

    print("summary")
    summary("hardness_N")
    summary("work_mJ")
    speedup = statistics.median(runs[(s, 1)]["wall_s"] / runs[(s, 100)]["wall_s"] for s in seeds)
    print(f"  wall time ratio (median, ms=1 / ms=100): {speedup:.1f}")


if __name__ == "__main__":
    main()
