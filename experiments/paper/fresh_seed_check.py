#!/usr/bin/env python3
"""Re-simulates a campaign's calibrated parameters on packings the campaign never used.

A calibration is only as good as its re-simulation on new packings. For every moisture content
of a `pelletcal calibrate --format json` result (or of the `decisions_json` dumped from a
campaign archive), this runs `--pellets` pellets with seeds outside the campaign's (the
campaign derives its seeds by hashing; these are 10^9 + i), and reports per response the mean,
its 95 % interval, delta against the measurement, and whether the campaign's own reported
interval of the mean contains the new mean.

    python3 experiments/paper/fresh_seed_check.py out/paper_campaign.json --pellets 30 --jobs 2

The simulation settings are the campaign file's [simulation] table (default
experiments/paper/campaign.toml), judged by the campaign's quasi-static rules: the second
compression only when a matched response is measured on it, and a pellet that fails is run
again on its packing at half the plate speed (twice the averaging window), up to the campaign's
`quasi_static_reruns`, as the campaign does. Pellets that still fail are counted, not hidden.
"""
import argparse
import concurrent.futures
import json
import math
import pathlib
import statistics
import subprocess
import sys
import tempfile
import tomllib

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from rate_study import PROGRAM, merged, single_loading, t95, write_toml  # noqa: E402

HERE = pathlib.Path(__file__).resolve().parent
FIRST_SEED = 1_000_000_000


def campaign_results(path):
    data = json.loads(pathlib.Path(path).read_text())
    if "results" in data:
        return data["results"]
    return [v for k, v in sorted(data.items()) if k.startswith("moisture_")]  # an archive's decisions


def responses_of(campaign):
    """Measured column -> metric key of the simulate JSON's "tpa" table."""
    metric_key = {"hardness": "hardness_N", "paper_chewiness": "area1_mJ", "area1": "area1_mJ",
                  "springiness": "springiness_mm", "elasticity": "springiness_mm",
                  "gumminess": "gumminess_N", "tackiness": "gumminess_N", "chewiness": "chewiness_mJ",
                  "work_first_compression": "work_first_compression_mJ"}
    out = {}
    for column, spec in campaign["responses"].items():
        metric = spec["metric"] if isinstance(spec, dict) else spec
        if metric in metric_key:
            out[column] = metric_key[metric]
    return out


# The metrics measured on the second compression (core::TpaMetricTable's second_compression flag),
# with the paper's names for two of them (core::FindMetric's aliases).
SECOND_COMPRESSION_METRICS = {"area2", "cohesiveness", "springiness", "springiness_ratio", "gumminess", "chewiness",
                              "chewiness_ratio", "elasticity", "tackiness"}


def judges_second_compression(campaign):
    """The campaign's rule (docs/calibrate.md): unless [simulation.quasi_static] says otherwise, the
    second compression is judged only when a matched response is measured on it."""
    given = campaign["simulation"].get("quasi_static", {}).get("judge_second_compression")
    if given is not None:
        return bool(given)
    for spec in campaign["responses"].values():
        # A response without a weight is reported only, as in the campaign (weight 0).
        metric, weight = (spec["metric"], spec.get("weight", 0.0)) if isinstance(spec, dict) else (spec, 0.0)
        if weight > 0 and metric in SECOND_COMPRESSION_METRICS:
            return True
    return False


def simulate_quasi_static(config, seed, parameters, speed_mm_s, window_ms, reruns):
    """One fresh pellet; repeated at half the speed while it fails the check, up to `reruns` times.
    Returns (run, number of repeats)."""
    run = simulate(config, seed, parameters)
    repeats = 0
    while not run["quasi_static"]["pass"] and repeats < reruns:
        repeats += 1
        extra = [f"tpa.plate_speed_mm_s={speed_mm_s / 2 ** repeats!r}"]
        if window_ms:
            extra.append(f"analysis.averaging_window_ms={window_ms * 2 ** repeats!r}")
        run = simulate(config, seed, parameters, extra)
    return run, repeats


# A calibration's further factors (docs/calibrate.md "Further factors"): report name -> the
# `simulate` key it sets, in SI.
FURTHER_FACTOR_KEYS = {"grain_friction": "particle.friction_sliding",
                       "grain_rolling_friction": "particle.friction_rolling",
                       "grain_youngs_modulus_Pa": "particle.youngs_modulus_pa",
                       "bond_yield_ratio": "bond.yield_ratio", "bond_hardening_ratio": "bond.hardening_ratio",
                       "bond_residual_ratio": "bond.residual_ratio", "bond_plateau_ratio": "bond.plateau_ratio",
                       "bond_damage_ratio": "bond.damage_ratio", "bond_creep_ratio": "bond.creep_ratio",
                       "bond_creep_time_s": "bond.creep_time_s",
                       "plate_liquid_bridge_tension_N_m": "plate.liquid_bridge_tension_n_m"}


def simulate(config, seed, parameters, extra_sets=()):
    command = [str(PROGRAM), "simulate", "--config", config, "--format", "json", "--set", f"pellet.seed={seed}",
               "--set", f"calibration.bond_stiffness_n_m3={parameters['bond_stiffness_N_m3']!r}",
               "--set", f"calibration.critical_stress_pa={parameters['critical_stress_Pa']!r}",
               "--set", f"calibration.bond_radius_scale={parameters['bond_radius_scale']!r}"]
    for name, value in parameters.items():
        if name in FURTHER_FACTOR_KEYS:
            command += ["--set", f"{FURTHER_FACTOR_KEYS[name]}={value!r}"]
        elif name not in ("bond_stiffness_N_m3", "critical_stress_Pa", "bond_radius_scale"):
            sys.exit(f"fresh_seed_check.py: parameter {name!r} is not known to this script")
    for setting in extra_sets:
        command += ["--set", setting]
    run = json.loads(subprocess.run(command, check=True, capture_output=True, text=True).stdout)
    return run


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[1])
    p.add_argument("result", help="calibrate --format json output (or an archive's decisions_json)")
    p.add_argument("--campaign", default=str(HERE / "campaign.toml"))
    p.add_argument("--pellets", type=int, default=30)
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--moisture", type=int, action="append", help="only these moisture contents")
    p.add_argument("--json", help="write every run's metrics to this file")
    args = p.parse_args()
    with open(args.campaign, "rb") as f:
        campaign = tomllib.load(f)
    simulation = campaign["simulation"]
    simulation.setdefault("pellet", {})["loading"] = single_loading(campaign)
    simulation.setdefault("quasi_static", {})["judge_second_compression"] = judges_second_compression(campaign)
    speed_mm_s = simulation.get("tpa", {}).get("plate_speed_mm_s", 25.0)
    window_ms = simulation.get("analysis", {}).get("averaging_window_ms", 0.0)
    reruns = campaign["campaign"].get("quasi_static_reruns", 1) if campaign["campaign"].get(
        "require_quasi_static", True) else 0
    columns = responses_of(campaign)
    results = [r for r in campaign_results(args.result)
               if "parameters" in r and (not args.moisture or r["moisture_pct"] in args.moisture)]
    seeds = [FIRST_SEED + i for i in range(args.pellets)]
    # One configuration per moisture content: the campaign's [simulation] with that content's
    # [moisture.N.simulation] merged in.
    configs = {}
    for r in results:
        m = r["moisture_pct"]
        override = campaign.get("moisture", {}).get(str(m), {}).get("simulation", {})
        configs[m] = tempfile.NamedTemporaryFile("w", suffix=".toml", delete=False)
        write_toml(merged(simulation, override), configs[m])
        configs[m].close()
    try:
        with concurrent.futures.ThreadPoolExecutor(args.jobs) as pool:
            jobs = {(r["moisture_pct"], s): pool.submit(simulate_quasi_static, configs[r["moisture_pct"]].name, s,
                                                         r["parameters"], speed_mm_s, window_ms, reruns)
                    for r in results for s in seeds}
            done = {k: f.result() for k, f in jobs.items()}
            runs = {k: v[0] for k, v in done.items()}
            repeats = {k: v[1] for k, v in done.items()}
    finally:
        for config in configs.values():
            pathlib.Path(config.name).unlink()

    record = {}
    for r in results:
        m = r["moisture_pct"]
        rs = [runs[(m, s)] for s in seeds]
        qs_fail = sum(1 for run in rs if not run["quasi_static"]["pass"])
        slower = sum(1 for s in seeds if repeats[(m, s)] > 0)
        confirmed = r.get("confirmed_on_fresh_seeds", False)
        print(f"moisture {m} % ({r['status']}): {len(rs)} fresh pellets, {slower} repeated more slowly, {qs_fail} "
              f"still not quasi-static (the campaign's criteria)")
        if not confirmed:
            print("  the campaign's figures are its verification pellets, which helped choose the round and when to "
                  "stop: the comparison below is indicative only")
        record[m] = {"pellets": len(rs), "repeated_slower": slower, "not_quasi_static": qs_fail,
                     "parameters": r["parameters"], "campaign_confirmed_on_fresh_seeds": confirmed}
        for column, key in columns.items():
            v = [run["tpa"][key] for run in rs]
            mean, sd = statistics.mean(v), statistics.stdev(v)
            half = t95(len(v) - 1) * sd / math.sqrt(len(v))
            measured = (r.get("measured", {}).get(column) or {}).get("mean")
            camp = r.get("verified", {}).get(column, {})
            line = f"  {column:22s} mean {mean:9.4f} +- {half:.4f} (95 %)"
            entry = {"mean": mean, "sd": sd, "half_width": half, "n": len(v)}
            if measured:
                d, dlo, dhi = (100 * (x - measured) / measured for x in (mean, mean - half, mean + half))
                line += f"  delta {d:+7.2f} % [{dlo:+.2f}, {dhi:+.2f}]"
                entry.update(delta_percent=d, delta_low_percent=dlo, delta_high_percent=dhi)
                di = r.get("delta_interval_percent", {}).get(column, {})
                if di.get("low") is not None and di.get("high") is not None:
                    inside = di["low"] <= d <= di["high"]
                    line += f"; campaign's interval [{di['low']:+.2f}, {di['high']:+.2f}] " + \
                            ("contains it" if inside else "does NOT contain it")
                    entry["inside_campaign_interval"] = inside
            if camp.get("mean") is not None:
                line += f"  (campaign mean {camp['mean']:.4f}, n {camp.get('n')})"
                if camp.get("sd") is not None and camp.get("n", 0) > 1:
                    # Both means carry their pellets' scatter, so "the campaign's interval contains
                    # the new mean" fails by chance far more often than 5 %: the fair check is the
                    # Welch interval of the difference of the two means.
                    se_new, se_camp = sd / math.sqrt(len(v)), camp["sd"] / math.sqrt(camp["n"])
                    se = math.hypot(se_new, se_camp)
                    df = se ** 4 / (se_new ** 4 / (len(v) - 1) + se_camp ** 4 / (camp["n"] - 1)) if se > 0 else 1
                    diff = mean - camp["mean"]
                    lo, hi = diff - t95(df) * se, diff + t95(df) * se
                    consistent = lo <= 0.0 <= hi
                    line += (f"\n  {'':22s} new - campaign {diff:+.4f} [{lo:+.4f}, {hi:+.4f}] (Welch 95 %): "
                             + ("consistent" if consistent else "NOT consistent"))
                    entry.update(difference=diff, difference_low=lo, difference_high=hi,
                                 consistent_with_campaign=consistent)
            print(line)
            record[m][column] = entry
    if args.json:
        pathlib.Path(args.json).write_text(json.dumps(record, indent=1))


if __name__ == "__main__":
    main()
