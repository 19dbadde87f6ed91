#!/usr/bin/env python3
"""The calibration campaign's result beside the paper's Tables 6-7, as Markdown.

    build/bin/pelletcal calibrate --config experiments/paper/campaign.toml \\
        --measurements experiments/paper/table1_tpa_measured.csv --jobs 2 \\
        --archive out/paper_campaign.h5 --format json -o out/paper_campaign.json
    python3 experiments/paper/calibration_table.py out/paper_campaign.json

Reads the JSON that `pelletcal calibrate --format json` printed and
tables6_7_paper_calibrated.csv (beside this script); prints one row per moisture content for
pelletcal and one for the paper, then the wall time per moisture content.
"""
import csv
import json
import pathlib
import sys

HERE = pathlib.Path(__file__).resolve().parent


def percent(simulated, measured):
    return 100.0 * abs(simulated - measured) / measured


def main():
    if len(sys.argv) != 2:
        sys.exit("usage: calibration_table.py CAMPAIGN.json")
    path = pathlib.Path(sys.argv[1])
    try:
        campaign = json.loads(path.read_text())
        results = campaign["results"]
    except (OSError, ValueError, KeyError, TypeError) as e:
        sys.exit(f"{path}: not the JSON of `pelletcal calibrate --format json` ({type(e).__name__}: {e})")
    if not results or any("parameters" not in r for r in results):
        sys.exit(f"{path}: a result has no parameters (the campaign did not finish a round)")
    with open(HERE / "tables6_7_paper_calibrated.csv", newline="") as f:
        paper = {int(r["moisture_pct"]): r for r in csv.DictReader(f)}

    print("| moisture | source | status | k_n (N/m³) | σ_c (kPa) | λ_B | hardness sim (N) | exp (N) | δ | "
          "chewiness sim (mJ) | exp (mJ) | δ |")
    print("|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for r in results:
        m = r["moisture_pct"]
        p, v, meas, d = r["parameters"], r["verified"], r["measured"], r["delta_percent"]
        rounds = r["rounds_run"]
        status = f"{r['status']} (round {r['round']} of {rounds})"
        print(f"| {m} % | pelletcal | {status} | {p['bond_stiffness_N_m3']:.3g} | {p['critical_stress_Pa'] / 1e3:.1f} | "
              f"{p['bond_radius_scale']:.3f} | {v['hardness_N']['mean']:.2f} ± {v['hardness_N']['sd']:.2f} | "
              f"{meas['hardness_N']['mean']:.2f} | {d['hardness_N']:.2f} % | "
              f"{v['chewiness_mJ']['mean']:.2f} ± {v['chewiness_mJ']['sd']:.2f} | {meas['chewiness_mJ']['mean']:.2f} | "
              f"{d['chewiness_mJ']:.2f} % |")
        if m in paper:
            q = paper[m]
            hs, he = float(q["sim_hardness_N"]), float(q["exp_hardness_N"])
            cs, ce = float(q["sim_chewiness_mJ"]), float(q["exp_chewiness_mJ"])
            print(f"| {m} % | paper | – | \"{q['stiffness_coefficient']}e6 N/m\" | {q['critical_stress_kPa']} | "
                  f"\"{q['bonding_radius_mm']} mm\" | {hs:.2f} ± {q['sim_hardness_sd']} | {he:.2f} | "
                  f"{percent(hs, he):.2f} % | {cs:.2f} ± {q['sim_chewiness_sd']} | {ce:.2f} | {percent(cs, ce):.2f} % |")
    print()
    print("| moisture | rounds | runs | wall time (s) |")
    print("|---|---:|---:|---:|")
    for r in results:
        print(f"| {r['moisture_pct']} % | {r['rounds_run']} | {r['runs']} | {r['wall_s']:.0f} |")
    print(f"| all | | {campaign['runs_simulated'] + campaign['runs_resumed']} | {campaign['wall_s']:.0f} |")


if __name__ == "__main__":
    main()
