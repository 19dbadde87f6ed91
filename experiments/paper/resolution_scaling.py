#!/usr/bin/env python3
"""Which bond parameters carry a calibration from one sphere size to another.

A calibrated parameter set describes a discretisation: simulated with smaller spheres at the
same bond parameters, the pellet changes (experiments/paper/README.md, "Resolution"). This
script re-simulates one calibrated point at several sphere radii, on packings matched in solid
fraction and bonds per sphere (by default those of the pellets the calibration's verdict rests
on), under several *transfer rules*, and prints each radius's mean
hardness, first-cycle work, springiness and gumminess with its shift against the first radius
(Welch 95 %). A transfer rule says how a parameter is carried from the first radius R0 to R:

    fixed      every parameter as calibrated (`calibrate --resolution-check`, its default)
    modulus    bond stiffness k_n x R0/R (`--resolution-transfer modulus`): the bond modulus k_n (R_i + R_j) is held, so the
               pellet's elastic stiffness does not fall with the sphere size
    length     softening ratio h x (R/R0)^g (g = 1, `--softening-exponent`): with g = 1 the plastic
               displacement at which a bond has softened away, R_B/|h|, is held as a length
    both       modulus and length

    python3 experiments/paper/resolution_scaling.py --result out/fast3/result.json \
        --campaign experiments/paper/campaign_fast.toml --moisture 12 \
        --radii 0.4 0.3175 0.252 --rules fixed modulus both --pellets 12 --jobs 2

PELLETCAL_PROGRAM selects the binary (default build/bin/pelletcal). `--json FILE` writes every run.
"""
import argparse
import concurrent.futures
import json
import math
import pathlib
import statistics
import subprocess
import sys
import tomllib

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from fresh_seed_check import FURTHER_FACTOR_KEYS  # noqa: E402
from rate_study import PROGRAM, RESPONSES, simulate, simulation_config, t95  # noqa: E402

RULES = ("fixed", "modulus", "length", "both")


def welch(a, b):
    """Shift of mean(b) against mean(a) in percent of mean(a), with the half width of its 95 %
    interval: the delta-method interval of the ratio mean(b)/mean(a) with Welch-Satterthwaite
    degrees of freedom (rounded down), as `calibrate --resolution-check` computes it."""
    ma, mb = statistics.mean(a), statistics.mean(b)
    ratio = mb / ma
    va = ratio ** 2 * statistics.variance(a) / len(a)  # in units of mean(a)^2
    vb = statistics.variance(b) / len(b)
    df = (va + vb) ** 2 / (va ** 2 / (len(a) - 1) + vb ** 2 / (len(b) - 1)) if va + vb > 0 else 1e9
    half = t95(max(1, math.floor(df))) * math.sqrt(va + vb)
    return 100 * (ratio - 1), 100 * half / abs(ma)


def simulate_or_fail(config, seed, sets):
    """One run's metrics, or {"failed": why} when it did not complete (left out of the statistics)."""
    try:
        return simulate(config, seed, sets)
    except subprocess.CalledProcessError as e:
        lines = (e.stderr or "").strip().splitlines()
        return {"failed": lines[-1] if lines else f"exit {e.returncode}"}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--result", required=True, help="a calibrate --format json result")
    parser.add_argument("--campaign", required=True, help="the campaign file the result came from")
    parser.add_argument("--moisture", type=int, required=True)
    parser.add_argument("--radii", type=float, nargs="+", required=True, help="sphere radii, mm; the first is R0")
    parser.add_argument("--rules", nargs="+", default=["fixed", "both"], choices=RULES)
    parser.add_argument("--softening-exponent", type=float, default=1.0,
                        help="g of the length and both rules: h x (R/R0)^g")
    parser.add_argument("--pellets", type=int, default=12)
    parser.add_argument("--first-seed", type=int, default=3_000_000_001)
    parser.add_argument("--solid-fraction", type=float,
                        help="default: the mean of the result's pellets (its reported round's)")
    parser.add_argument("--coordination", type=float, help="bonds per sphere; default: as --solid-fraction")
    parser.add_argument("--set", dest="fixed", action="append", default=[], metavar="KEY=VALUE")
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--json", help="write every run's metrics here")
    args = parser.parse_args()
    if args.pellets < 2:
        sys.exit("--pellets: need at least 2 for an interval")

    result = json.load(open(args.result))
    row = next((m for m in result["results"] if m["moisture_pct"] == args.moisture), None)
    if row is None:
        sys.exit(f"--moisture {args.moisture}: not in {args.result}")
    p = row["parameters"]
    # Every radius is packed like the pellets the calibration's verdict rests on.
    packing = next((d["packing"] for d in row.get("round_decisions", []) if d["round"] == row["round"]), {})
    for name, given in (("solid_fraction", args.solid_fraction), ("bonds_per_particle", args.coordination)):
        if given is None and not (packing.get(name) or {}).get("mean"):
            sys.exit(f"--result: no {name} of the reported round's pellets; give it (--solid-fraction, --coordination)")
    solid_fraction = args.solid_fraction if args.solid_fraction is not None else packing["solid_fraction"]["mean"]
    coordination = args.coordination if args.coordination is not None else packing["bonds_per_particle"]["mean"]
    stiffness, stress, scale = p["bond_stiffness_N_m3"], p["critical_stress_Pa"], p["bond_radius_scale"]
    # The calibrated further factors (a softening ratio the design varied, ...) over the
    # campaign's fixed settings; h from whichever gives it.
    further = {}
    for name, value in p.items():
        if name in FURTHER_FACTOR_KEYS:
            further[FURTHER_FACTOR_KEYS[name]] = value
        elif name not in ("bond_stiffness_N_m3", "critical_stress_Pa", "bond_radius_scale"):
            sys.exit(f"--result: parameter {name!r} is not known to this script")
    with open(args.campaign, "rb") as f:
        campaign = tomllib.load(f)
    merged_bond = dict(campaign.get("simulation", {}).get("bond", {}))
    merged_bond.update(campaign.get("moisture", {}).get(str(args.moisture), {}).get("simulation", {}).get("bond", {}))
    h0 = float(further.pop("bond.hardening_ratio", merged_bond.get("hardening_ratio", 0.0)))
    config = simulation_config(args.campaign, stiffness, stress, scale, moisture=args.moisture)
    r0 = args.radii[0]
    seeds = [args.first_seed + i for i in range(args.pellets)]

    jobs = []
    for rule in args.rules:
        for radius in args.radii:
            k = stiffness * (r0 / radius if rule in ("modulus", "both") else 1.0)
            h = h0 * ((radius / r0) ** args.softening_exponent if rule in ("length", "both") else 1.0)
            sets = [f"pellet.particle_radius_mm={radius!r}", "pellet.particle_count=0",
                    f"pellet.solid_fraction={solid_fraction!r}", f"bond.coordination={coordination!r}",
                    "bond.creation_scale=1.5", f"calibration.bond_stiffness_n_m3={k!r}",
                    f"bond.hardening_ratio={h!r}"] + [f"{k}={v!r}" for k, v in further.items()] + args.fixed
            for seed in seeds:
                jobs.append((rule, radius, seed, sets))
    # A run the rules share (every rule at R0 is the calibration itself) is simulated once.
    unique = list(dict.fromkeys((j[2], tuple(j[3])) for j in jobs))
    print(f"{args.moisture} % point of {args.result}: k_n {stiffness:.4g} N/m^3, sigma_c {stress / 1e6:.4g} MPa, "
          f"lambda_B {scale:.4g}, h {h0:g}{''.join(f', {k} {v:g}' for k, v in further.items())}; "
          f"solid fraction {solid_fraction:.4f}, {coordination:.3f} bonds per sphere; {len(unique)} runs on {args.jobs} jobs", file=sys.stderr)
    with concurrent.futures.ThreadPoolExecutor(max_workers=args.jobs) as pool:
        done = dict(zip(unique, pool.map(lambda u: simulate_or_fail(config, u[0], list(u[1])), unique)))
    outs = [done[(j[2], tuple(j[3]))] for j in jobs]

    runs, failed = {}, {}
    for (rule, radius, seed, _), out in zip(jobs, outs):
        if "failed" in out or not all(math.isfinite(out.get(label) or math.nan) for label, _ in RESPONSES):
            failed.setdefault((rule, radius), []).append(f"seed {seed}: {out.get('failed', 'a metric is undefined')}")
        else:
            runs.setdefault((rule, radius), []).append(out)
    labels = [label for label, _ in RESPONSES]
    print(f"rule     R mm   " + "  ".join(f"{label:>28}" for label in labels) + "  quasi-static")
    for rule in args.rules:
        base = runs.get((rule, r0), [])
        for radius in args.radii:
            here = runs.get((rule, radius), [])
            if len(here) < 2 or len(base) < 2:
                print(f"{rule:8} {radius:5.3f}  fewer than 2 completed runs here or at R0")
                continue
            cells = []
            for label in labels:
                values = [o[label] for o in here]
                mean = statistics.mean(values)
                if radius == r0:
                    cells.append(f"{mean:10.4g} {'':>17}")
                else:
                    shift, half = welch([o[label] for o in base], values)
                    cells.append(f"{mean:10.4g} {shift:+7.1f} ± {half:4.1f} %")
            qs = sum(1 for o in here if o["quasi_static"].get("pass", False))
            print(f"{rule:8} {radius:5.3f}  " + "  ".join(f"{c:>28}" for c in cells) + f"  {qs}/{len(here)}")
    for (rule, radius), why in failed.items():
        print(f"{rule} {radius} mm: {len(why)} run(s) did not complete, left out ({why[0]})")
    if args.json:
        record = {"program": str(PROGRAM), "result": args.result, "campaign": args.campaign, "moisture_pct": args.moisture,
                  "solid_fraction": solid_fraction, "bonds_per_particle": coordination,
                  "softening_exponent": args.softening_exponent,
                  "seeds": seeds, "radii_mm": args.radii, "overrides": args.fixed,
                  "runs": [{"rule": j[0], "particle_radius_mm": j[1], "seed": j[2], **o} for j, o in zip(jobs, outs)]}
        pathlib.Path(args.json).write_text(json.dumps(record, indent=1))


if __name__ == "__main__":
    main()
