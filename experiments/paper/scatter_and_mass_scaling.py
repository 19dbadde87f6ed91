#!/usr/bin/env python3
"""Packing scatter of the sample pellet and the effect of mass scaling, measured.

The paper campaign (campaign.toml) runs every simulation with mass scaling 100 and verifies
with 30 replicate pellets. This script shows why both are sound, with the campaign's own
[simulation] table and the bond parameters given below (default: near the 10 % optimum):

  * the spread over `--seeds` packing seeds (at the campaign's mass scaling) is the packing
    scatter that the verification must average out;
  * the first `--paired` seeds are also simulated at mass scaling 1 (true density): the paired
    differences show what mass scaling changes for one and the same packing.

    python3 experiments/paper/scatter_and_mass_scaling.py --seeds 30 --paired 8 --jobs 2

Metrics: hardness (N) and the paper's "chewiness", area1 = first-cycle work (mJ), as matched
by the campaign. Prints one line per seed and a summary. Needs build/bin/pelletcal.
"""
import argparse
import concurrent.futures
import json
import pathlib
import statistics
import subprocess
import sys
import tempfile
import tomllib

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from rate_study import write_toml  # noqa: E402  (one TOML writer for the experiment scripts)

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parent.parent
PROGRAM = ROOT / "build" / "bin" / "pelletcal"


def simulation_config(args):
    """The campaign's [simulation] table plus the bond parameters, as a simulate config file."""
    with open(HERE / "campaign.toml", "rb") as f:
        campaign = tomllib.load(f)
    simulation = campaign["simulation"]
    simulation["calibration"] = {"bond_stiffness_n_m3": float(args.stiffness),
                                 "critical_stress_kpa": float(args.stress_kpa),
                                 "bond_radius_scale": float(args.radius_scale)}
    simulation.setdefault("pellet", {})["loading"] = campaign["campaign"].get("loading", "axial")
    config = tempfile.NamedTemporaryFile("w", suffix=".toml", delete=False)
    write_toml(simulation, config)
    config.close()
    return config.name, simulation.get("numerics", {}).get("mass_scaling", 1.0)


def simulate(config, seed, mass_scaling):
    command = [str(PROGRAM), "simulate", "--config", config, "--format", "json",
               "--set", f"numerics.mass_scaling={mass_scaling}", "--set", f"pellet.seed={seed}"]
    out = subprocess.run(command, check=True, capture_output=True, text=True).stdout
    run = json.loads(out)
    return {"hardness_N": run["tpa"]["hardness_N"], "chewiness_mJ": run["tpa"]["area1_mJ"],
            "wall_s": run["wall_s"]}


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[1])
    p.add_argument("--seeds", type=int, default=30, help="packing seeds at the campaign's mass scaling")
    p.add_argument("--paired", type=int, default=8, help="of those, seeds also run at mass scaling 1")
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--stiffness", default="1.9e9", help="bond stiffness, N/m^3")
    p.add_argument("--stress-kpa", default="720", help="critical stress, kPa")
    p.add_argument("--radius-scale", default="1.09")
    args = p.parse_args()
    if not PROGRAM.exists():
        sys.exit(f"{PROGRAM}: not built (run scripts/build.sh)")
    if args.seeds < 2 or not 0 <= args.paired <= args.seeds:
        sys.exit("need --seeds >= 2 and 0 <= --paired <= --seeds")
    config, scaling = simulation_config(args)
    seeds = list(range(1, args.seeds + 1))
    paired = seeds[:args.paired]
    try:
        with concurrent.futures.ThreadPoolExecutor(args.jobs) as pool:
            jobs = {(s, scaling): pool.submit(simulate, config, s, scaling) for s in seeds}
            jobs.update({(s, 1.0): pool.submit(simulate, config, s, 1.0) for s in paired})
            runs = {k: f.result() for k, f in jobs.items()}
    finally:
        pathlib.Path(config).unlink()

    metrics = ("hardness_N", "chewiness_mJ")
    print(f"seed  " + "  ".join(f"{m}(ms={scaling:g})" for m in metrics) + "  " +
          "  ".join(f"{m}(ms=1)" for m in metrics))
    for s in seeds:
        row = [f"{runs[(s, scaling)][m]:10.3f}" for m in metrics]
        if (s, 1.0) in runs:
            row += [f"{runs[(s, 1.0)][m]:10.3f}" for m in metrics]
        print(f"{s:4d}  " + "  ".join(row))

    print("summary")
    for m in metrics:
        v = [runs[(s, scaling)][m] for s in seeds]
        mean = statistics.mean(v)
        cv = statistics.stdev(v) / mean * 100
        print(f"  {m}: {len(v)} packings at mass scaling {scaling:g}: mean {mean:.3f}, CV {cv:.1f} %,"
              f" standard error of a 30-pellet mean {cv / 30 ** 0.5:.1f} %")
        if len(paired) >= 2:
            d = [abs(runs[(s, scaling)][m] / runs[(s, 1.0)][m] - 1) * 100 for s in paired]
            a = statistics.mean(runs[(s, 1.0)][m] for s in paired)
            b = statistics.mean(runs[(s, scaling)][m] for s in paired)
            print(f"  {m}: same packing, mass scaling {scaling:g} vs 1 ({len(paired)} seeds): median |difference|"
                  f" {statistics.median(d):.1f} %, largest {max(d):.1f} %; means {b:.3f} vs {a:.3f}"
                  f" ({(b / a - 1) * 100:+.1f} %)")
    if len(paired) >= 1:
        ratio = statistics.median(runs[(s, 1.0)]["wall_s"] / runs[(s, scaling)]["wall_s"] for s in paired)
        print(f"  wall time per run, median ratio mass scaling 1 / {scaling:g}: {ratio:.1f}")


if __name__ == "__main__":
    main()
