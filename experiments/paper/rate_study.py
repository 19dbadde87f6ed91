#!/usr/bin/env python3
"""Paired rate study: the same packings simulated under several loading-rate settings.

A calibrated response is only meaningful if it does not depend on how fast the plate moves
(quasi-static loading). This script simulates every packing seed once per *variant* (a set of
`--set` overrides on top of the campaign's [simulation] table and the given bond parameters)
and reports, for each variant against the first one, the paired shift of the mean response with
its 95 % confidence interval (paired t), and how many runs pass each quasi-static criterion.

    python3 experiments/paper/rate_study.py --seeds 12 --jobs 2 \
        --variant "v50_s100:tpa.plate_speed_mm_s=50,numerics.mass_scaling=100" \
        --variant "v25_s100:tpa.plate_speed_mm_s=25,numerics.mass_scaling=100"

The effective speed of a run is v * sqrt(mass_scaling) (the inertial number is proportional to
it, docs/model.md §3.4), so halving v or dividing the mass scaling by 4 are the two ways of
halving it. Needs build/bin/pelletcal (or $PELLETCAL_PROGRAM). Prints a table; `--json FILE` also writes every run.
"""
import argparse
import concurrent.futures
import json
import math
import os
import pathlib
import statistics
import subprocess
import sys
import tempfile
import tomllib

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parent.parent
# PELLETCAL_PROGRAM picks another build (for example a copy that a rebuild cannot replace mid-run).
PROGRAM = pathlib.Path(os.environ.get("PELLETCAL_PROGRAM", ROOT / "build" / "bin" / "pelletcal"))

# Responses reported per run: (label, key in the run JSON's "tpa" table).
RESPONSES = (("hardness_N", "hardness_N"), ("first_cycle_work_mJ", "area1_mJ"),
             ("springiness_mm", "springiness_mm"), ("gumminess_N", "gumminess_N"))

# Two-sided 95 % Student t quantiles for small samples (df -> t); df > 30 uses 1.96 + 2.4/df.
T95 = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776, 5: 2.571, 6: 2.447, 7: 2.365, 8: 2.306, 9: 2.262,
       10: 2.228, 11: 2.201, 12: 2.179, 13: 2.160, 14: 2.145, 15: 2.131, 16: 2.120, 17: 2.110,
       18: 2.101, 19: 2.093, 20: 2.086, 21: 2.080, 22: 2.074, 23: 2.069, 24: 2.064, 25: 2.060,
       26: 2.056, 27: 2.052, 28: 2.048, 29: 2.045, 30: 2.042}


def t95(df):
    """Two-sided 95 % Student t quantile: the table at integer df up to 30, otherwise the
    Cornish-Fisher expansion in 1/df (Abramowitz & Stegun 26.7.5; within 0.002 for df >= 3)."""
    if df in T95:
        return T95[df]
    z = 1.959963984540054
    g1 = (z ** 3 + z) / 4
    g2 = (5 * z ** 5 + 16 * z ** 3 + 3 * z) / 96
    g3 = (3 * z ** 7 + 19 * z ** 5 + 17 * z ** 3 - 15 * z) / 384
    g4 = (79 * z ** 9 + 776 * z ** 7 + 1482 * z ** 5 - 1920 * z ** 3 - 945 * z) / 92160
    return z + g1 / df + g2 / df ** 2 + g3 / df ** 3 + g4 / df ** 4


def toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return json.dumps(v)
    return repr(v)


def write_toml(table, out, prefix=""):
    """Writes a nested dict of scalars as TOML sections (enough for a simulate config)."""
    scalars = {k: v for k, v in table.items() if not isinstance(v, dict)}
    if scalars:
        if prefix:
            out.write(f"[{prefix}]\n")
        for k, v in scalars.items():
            out.write(f"{k} = {toml_value(v)}\n")
    for k, v in table.items():
        if isinstance(v, dict):
            write_toml(v, out, f"{prefix}.{k}" if prefix else k)


def single_loading(campaign):
    """The campaign's one loading direction; a joint campaign (a list) cannot be re-simulated as one."""
    loading = campaign["campaign"].get("loading", "axial")
    if not isinstance(loading, str) or "," in loading:
        sys.exit(f"a campaign calibrated against several loading directions ({loading}) is re-simulated one "
                 "direction at a time: copy it with loading = \"axial\" or \"radial\"")
    return loading


def merged(base, override):
    """`base` with the tables of `override` merged in, key by key (a campaign's [moisture.N.simulation])."""
    out = dict(base)
    for key, value in override.items():
        out[key] = merged(out.get(key, {}), value) if isinstance(value, dict) else value
    return out


def simulation_config(campaign_path, stiffness, stress_pa, radius_scale, moisture=None):
    """The campaign's [simulation] table plus the bond parameters, as a simulate config file. With
    `moisture`, that content's [moisture.N.simulation] is merged in; without it a campaign that has
    such tables is used with its shared settings only, and a warning names them (pass their keys
    as overrides, as the commands in experiments/paper/README.md do)."""
    with open(campaign_path, "rb") as f:
        campaign = tomllib.load(f)
    simulation = campaign["simulation"]
    per_content = {m: t["simulation"] for m, t in campaign.get("moisture", {}).items() if "simulation" in t}
    if moisture is not None:
        simulation = merged(simulation, per_content.get(str(moisture), {}))
    elif per_content:
        print(f"warning: {campaign_path} sets [moisture.N.simulation] for {', '.join(sorted(per_content, key=int))} %; "
              "only its shared [simulation] is used here", file=sys.stderr)
    simulation["calibration"] = {"bond_stiffness_n_m3": float(stiffness),
                                 "critical_stress_pa": float(stress_pa),
                                 "bond_radius_scale": float(radius_scale)}
    simulation.setdefault("pellet", {})["loading"] = single_loading(campaign)
    config = tempfile.NamedTemporaryFile("w", suffix=".toml", delete=False)
    write_toml(simulation, config)
    config.close()
    return config.name


def simulate(config, seed, overrides):
    command = [str(PROGRAM), "simulate", "--config", config, "--format", "json",
               "--set", f"pellet.seed={seed}"]
    for o in overrides:
        command += ["--set", o]
    run = json.loads(subprocess.run(command, check=True, capture_output=True, text=True).stdout)
    out = {label: run["tpa"][key] for label, key in RESPONSES}
    out["wall_s"] = run["wall_s"]
    out["quasi_static"] = run["quasi_static"]
    return out


def parse_variant(text):
    name, _, sets = text.partition(":")
    if not name or not sets:
        sys.exit(f"--variant {text!r}: expected NAME:key=value[,key=value...]")
    return name, [s.strip() for s in sets.split(",") if s.strip()]


def paired_shift(a, b):
    """Mean of b/a - 1 over pairs is not the shift of the mean; report the shift of the mean
    ratio with a delta-method interval from the paired differences."""
    n = len(a)
    ma = statistics.mean(a)
    d = [y - x for x, y in zip(a, b)]
    md = statistics.mean(d)
    half = t95(n - 1) * statistics.stdev(d) / math.sqrt(n) if n > 1 else math.inf
    return 100 * md / ma, 100 * half / ma


SEGMENTS = ("before_peak", "after_peak", "second_compression")


def qs_summary(runs, criteria):
    """Counts of runs passing, and the worst value per segment and quantity."""
    passed = sum(1 for r in runs if r["quasi_static"]["pass"])
    worst = {}
    for seg in SEGMENTS:
        for q in ("inertial_number", "force_imbalance_max", "kinetic_to_work_max", "kinetic_to_work_mean"):
            values = [r["quasi_static"][seg][q] for r in runs if r["quasi_static"][seg][q] is not None]
            worst[(seg, q)] = max(values) if values else None
    return passed, worst


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[1])
    p.add_argument("--campaign", default=str(HERE / "campaign.toml"), help="campaign TOML whose [simulation] is used")
    p.add_argument("--seeds", type=int, default=12, help="packing seeds 1..N (or --first-seed)")
    p.add_argument("--first-seed", type=int, default=1)
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--stiffness", default="1.9e9", help="bond stiffness, N/m^3")
    p.add_argument("--stress-pa", default="7.2e5", help="critical stress, Pa")
    p.add_argument("--radius-scale", default="1.09")
    p.add_argument("--moisture", type=int, help="merge this content's [moisture.N.simulation] of the campaign")
    p.add_argument("--variant", action="append", required=True, help="NAME:key=value,... (first is the reference)")
    p.add_argument("--json", help="write every run to this JSON file")
    args = p.parse_args()
    if not PROGRAM.exists():
        sys.exit(f"{PROGRAM}: not built (run scripts/build.sh)")
    if args.seeds < 2:
        sys.exit("--seeds: need at least 2 packings for an interval")
    variants = [parse_variant(v) for v in args.variant]
    config = simulation_config(args.campaign, args.stiffness, args.stress_pa, args.radius_scale, args.moisture)
    seeds = list(range(args.first_seed, args.first_seed + args.seeds))
    try:
        with concurrent.futures.ThreadPoolExecutor(args.jobs) as pool:
            jobs = {(name, s): pool.submit(simulate, config, s, sets) for name, sets in variants for s in seeds}
            runs = {k: f.result() for k, f in jobs.items()}
    finally:
        pathlib.Path(config).unlink()

    print(f"bond parameters: k_n = {args.stiffness} N/m^3, sigma_c = {args.stress_pa} Pa, "
          f"lambda_B = {args.radius_scale}; packings {seeds[0]}..{seeds[-1]} (n = {len(seeds)})")
    ref_name = variants[0][0]
    for name, sets in variants:
        rs = [runs[(name, s)] for s in seeds]
        passed, worst = qs_summary(rs, None)
        print(f"\n{name}: {' '.join(sets)}")
        print(f"  wall time per run: median {statistics.median(r['wall_s'] for r in rs):.2f} s")
        for label, _ in RESPONSES:
            v = [r[label] for r in rs]
            line = f"  {label:20s} mean {statistics.mean(v):9.4f}  CV {statistics.stdev(v) / statistics.mean(v) * 100 if statistics.mean(v) else 0:5.1f} %"
            if name != ref_name:
                a = [runs[(ref_name, s)][label] for s in seeds]
                if statistics.mean(a):
                    shift, half = paired_shift(a, v)
                    line += f"  paired shift vs {ref_name}: {shift:+6.2f} % +- {half:.2f} %"
            print(line)
        print(f"  quasi-static pass: {passed} / {len(rs)}")
        for seg in SEGMENTS:
            w = [worst[(seg, q)] for q in ("inertial_number", "force_imbalance_max", "kinetic_to_work_max", "kinetic_to_work_mean")]
            fmt = lambda x: "-" if x is None else f"{x:.3g}"
            print(f"    {seg:19s} max I {fmt(w[0]):>8s}  max imbalance {fmt(w[1]):>8s}  max KE/W {fmt(w[2]):>8s}"
                  f"  max mean KE/W {fmt(w[3]):>8s}")
        reasons = sorted({r["quasi_static"]["reason"] for r in rs if not r["quasi_static"]["pass"]})
        for reason in reasons[:4]:
            print(f"    e.g. {reason}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"variants": dict(variants), "seeds": seeds,
                       "runs": {f"{n}/{s}": r for (n, s), r in runs.items()}}, f, indent=1)


if __name__ == "__main__":
    main()
