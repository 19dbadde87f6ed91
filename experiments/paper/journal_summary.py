#!/usr/bin/env python3
"""Every group of runs in a campaign's journal, against Table 1: mean delta [95 % interval].

A campaign keeps each finished run as one HDF5 file in `<archive>.runs/` (docs/calibrate.md,
"Journal"), named `<key>-<hash>.h5` with keys such as `m08-r2-verify-17`, `m08-r1-design-04-p2`
or `m08-r2-confirm-3-slow1` (a repeat at a lower plate speed, which replaces its run). This
script groups the runs by moisture content, round, kind (design, level, verify, confirm) and
bond parameters, keeps the last repeat of each run, and prints for every group and every
measured metric of Table 1 the mean relative delta (mean - measured) / measured with its 95 %
Student-t interval over the pellets, plus how many runs passed the quasi-static check:

    python3 experiments/paper/journal_summary.py out/hardening8/campaign.h5.runs \
        [--measurements experiments/paper/table1_tpa_measured.csv] [--kind confirm] [--json out.json]

It reads only the run files (h5py), so it also summarises an interrupted campaign.
"""
import argparse
import collections
import csv
import json
import math
import pathlib
import re
import statistics
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from rate_study import t95  # noqa: E402

HERE = pathlib.Path(__file__).resolve().parent
# Table 1 column -> (run file attribute of /tpa, factor to Table 1's unit, label).
METRICS = [("hardness_N", "hardness_N", 1.0, "hardness"), ("chewiness_mJ", "area1_J", 1e3, "first-cycle work"),
           ("elasticity_mm", "springiness_m", 1e3, "springiness"), ("tackiness_N", "gumminess_N", 1.0, "gumminess")]
# A joint calibration's runs end in their direction: "m10-r1-design-07-p1-slow1-radial".
KEY = re.compile(r"^m(?P<moisture>\d+(?:\.\d+)?)-r(?P<round>\d+)-(?P<kind>[a-z]+)-(?P<rest>.+?)(?:-slow(?P<slow>\d+))?"
                 r"(?:-(?P<direction>axial|radial))?$")


def fail(message):
    sys.exit(f"journal_summary: {message}")


# The settings a campaign may vary besides the bond parameters (docs/calibrate.md "Further
# factors"): run-file key and label. A group is also split by these, and those that differ
# between the journal's runs are printed with each group.
FURTHER_FACTORS = [("particle.friction_sliding", "mu"), ("particle.friction_rolling", "mu_r"),
                   ("particle.youngs_modulus_pa", "E Pa"), ("bond.yield_ratio", "yield ratio"),
                   ("bond.hardening_ratio", "h"), ("bond.residual_ratio", "r"), ("bond.plateau_ratio", "s"),
                   ("bond.damage_ratio", "beta"), ("bond.creep_ratio", "q"), ("bond.creep_time_s", "tau s"),
                   ("plate.liquid_bridge_tension_n_m", "gamma N/m")]


def read_run(path, h5py):
    """One run file's record, or None when the run did not finish its TPA analysis."""
    try:
        with h5py.File(path, "r") as f:
            if "tpa" not in f or not f["tpa"].attrs.get("ok", 0):
                return None
            return {"point": tuple(float(f.attrs.get(f"calibration.{k}", math.nan))
                                   for k in ("bond_stiffness_n_m3", "critical_stress_pa", "bond_radius_scale")),
                    "settings": tuple(float(f.attrs.get(k, math.nan)) for k, _ in FURTHER_FACTORS),
                    "seed": int(f.attrs["pellet.seed"]),
                    "loading": str(f.attrs.get("pellet.loading", "axial")),
                    "quasi_static": bool(f["quasi_static"].attrs.get("pass", 0)) if "quasi_static" in f else False,
                    "tpa": {a: float(f["tpa"].attrs[a]) for a in ("hardness_N", "area1_J", "springiness_m", "gumminess_N")}}
    except (OSError, KeyError, ValueError) as e:
        fail(f"{path}: not a readable run file ({e})")


def read_runs(directory):
    try:
        import h5py  # only needed here; the module imports without it
    except ImportError:
        fail("needs the h5py module (Debian: python3-h5py)")
    # A journal keeps the files of every build that ran into it: per run key and bond point the
    # newest file counts, and a slower repeat replaces its run only if it is newer still (an
    # older build's repeat must not replace a newer build's run that passed).
    newest = {}
    for path in sorted(pathlib.Path(directory).glob("*.h5")):
        stem, _, _ = path.stem.rpartition("-")  # drop the run hash
        m = KEY.match(stem)
        if not m:
            continue
        run = read_run(path, h5py)
        if run is None:
            continue
        run.update(moisture=float(m["moisture"]), round=int(m["round"]), kind=m["kind"], slow=int(m["slow"] or 0),
                   mtime=path.stat().st_mtime)
        key = (m["moisture"], m["round"], m["kind"], m["rest"], m["direction"], run["point"], run["slow"])
        if key not in newest or newest[key]["mtime"] < run["mtime"]:
            newest[key] = run
    latest = {}
    for key in sorted(newest, key=lambda k: k[-1]):  # base runs first, then slow1, slow2
        run, base = newest[key], key[:-1]
        if base not in latest or (run["slow"] > latest[base]["slow"] and run["mtime"] >= latest[base]["mtime"]):
            latest[base] = run
    return list(latest.values())


def delta_interval(values, measured):
    deltas = [100.0 * (v - measured) / measured for v in values]
    mean = statistics.mean(deltas)
    half = t95(len(deltas) - 1) * statistics.stdev(deltas) / math.sqrt(len(deltas)) if len(deltas) > 1 else math.nan
    return mean, mean - half, mean + half


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", help="the campaign journal directory (<archive>.runs)")
    parser.add_argument("--measurements", default=str(HERE / "table1_tpa_measured.csv"))
    parser.add_argument("--loading", default=None, choices=["axial", "radial"],
                        help="only runs of this direction (default: every direction, each against its own row)")
    parser.add_argument("--kind", help="only this kind of run (design, level, verify, confirm)")
    parser.add_argument("--json", help="write the groups' figures here")
    args = parser.parse_args()
    if not pathlib.Path(args.runs).is_dir():
        sys.exit(f"journal_summary: runs directory '{args.runs}' does not exist")
    try:
        with open(args.measurements, newline="") as f:
            reader = csv.DictReader(f)
            needed = ["loading", "moisture_pct"] + [column for column, _, _, _ in METRICS]
            missing = [c for c in needed if c not in (reader.fieldnames or [])]
            if missing:
                fail(f"measurements '{args.measurements}': missing column '{missing[0]}'")
            table = {(r["loading"], float(r["moisture_pct"])): r for r in reader}
            for row in table.values():
                for column, _, _, _ in METRICS:
                    if not math.isfinite(float(row[column])) or float(row[column]) == 0.0:
                        fail(f"measurements '{args.measurements}': {column} = '{row[column]}' is not a non-zero number")
    except OSError as e:
        fail(f"measurements '{args.measurements}': {e.strerror}")
    except ValueError as e:
        fail(f"measurements '{args.measurements}': {e}")

    groups = collections.defaultdict(list)
    for run in read_runs(args.runs):
        if args.kind and run["kind"] != args.kind:
            continue
        if args.loading and run["loading"] != args.loading:
            continue  # a joint calibration's other direction
        if (run["loading"], run["moisture"]) not in table:
            fail(f"no {run['loading']} row for moisture {run['moisture']:g} % in '{args.measurements}'")
        groups[(run["moisture"], run["round"], run["kind"], run["point"] + run["settings"], run["loading"])].append(run)
    if not groups:
        sys.exit(f"journal_summary: no finished runs in '{args.runs}'" + (f" of kind '{args.kind}'" if args.kind else ""))

    varying = [i for i in range(len(FURTHER_FACTORS))
               if len({repr(key[3][3 + i]) for key in groups}) > 1]
    directions = {key[4] for key in groups}
    record = []
    for (moisture, rnd, kind, point, loading), runs in sorted(groups.items()):
        row = table[(loading, moisture)]
        passed = sum(r["quasi_static"] for r in runs)
        further = "".join(f", {FURTHER_FACTORS[i][1]} {point[3 + i]:.4g}" for i in varying)
        direction = f" {loading}" if len(directions) > 1 else ""
        print(f"{moisture:g} %{direction}, round {rnd}, {kind}: {len(runs)} pellets, k_n {point[0]:.4g} N/m^3, "
              f"sigma_c {point[1] / 1e6:.4g} MPa, lambda_B {point[2]:.4g}{further}; quasi-static {passed}/{len(runs)}")
        entry = {"moisture_pct": moisture, "loading": loading, "round": rnd, "kind": kind, "pellets": len(runs), "quasi_static_pass": passed,
                 "bond_stiffness_n_m3": point[0], "critical_stress_pa": point[1], "bond_radius_scale": point[2],
                 "settings": {FURTHER_FACTORS[i][0]: point[3 + i] for i in range(len(FURTHER_FACTORS))},
                 "seeds": sorted(r["seed"] for r in runs), "metrics": {}}
        for column, attribute, scale, label in METRICS:
            values = [scale * r["tpa"][attribute] for r in runs]
            measured = float(row[column])
            mean, low, high = delta_interval(values, measured)
            entry["metrics"][column] = {"mean": statistics.mean(values), "measured": measured, "delta_percent": mean,
                                        "delta_low_percent": low, "delta_high_percent": high}
            print(f"    {label:17s} {statistics.mean(values):9.4g} (measured {measured:g}): "
                  f"delta {mean:+6.1f} % [{low:+6.1f}, {high:+6.1f}]")
        record.append(entry)
    if args.json:
        path = pathlib.Path(args.json)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(path.suffix + ".tmp")
        finite = lambda v: v if not isinstance(v, float) or math.isfinite(v) else None  # noqa: E731
        for entry in record:
            for figures in entry["metrics"].values():
                figures.update({k: finite(v) for k, v in figures.items()})
        tmp.write_text(json.dumps({"runs_directory": args.runs, "loading": args.loading or sorted(directions), "groups": record}, indent=1,
                                  allow_nan=False))
        tmp.replace(path)


if __name__ == "__main__":
    main()
