#!/usr/bin/env python3
"""Times two pelletcal binaries (or one binary two ways) side by side on one simulate config.

The runs alternate A, B, A, B, ... so that both see the same machine load; the report gives
each side's median wall time and particle-steps per second (whole process: packing, run and
output), and the median of the paired ratios A/B. Every run's curve must be bit-identical to
the first run's (the same hardness and first-cycle work to the last bit), or the script says
which run differed:

    python3 experiments/bench/paired.py --config experiments/bench/pellet800.toml \\
        --pairs 7 OLD/bin/pelletcal build/bin/pelletcal
    python3 experiments/bench/paired.py --config experiments/bench/pellet800.toml \\
        --env-a PELLETCAL_VECTOR_LANES=4 build/bin/pelletcal build/bin/pelletcal

Extra `--set KEY=VALUE` overrides go to both sides, `--set-b KEY=VALUE` to side B only (one
build two ways, e.g. `--set-b tpa.clear_speed_factor=8`). With `--set-b` the two sides need not
give the same bits; each side's runs must still agree with that side's first run, and the ratio
is that of the whole run's wall time.
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import time


def run(binary, config, overrides, env):
    command = [binary, "simulate", "--config", config, "--format", "json", "-q"]
    for override in overrides:
        command += ["--set", override]
    start = time.monotonic()
    r = subprocess.run(command, capture_output=True, text=True, env=env)
    wall = time.monotonic() - start
    if r.returncode != 0:
        sys.exit(f"paired.py: {binary} exited {r.returncode}: {r.stderr.strip().splitlines()[-1] if r.stderr.strip() else ''}")
    j = json.loads(r.stdout)
    return wall, j["particles"] * j["steps"], (j["tpa"]["hardness_N"], j["tpa"]["area1_mJ"], j["steps"])


def environment(assignments):
    env = dict(os.environ)
    for a in assignments:
        key, sep, value = a.partition("=")
        if not sep or not key:
            sys.exit(f"paired.py: --env-a/--env-b wants KEY=VALUE, got {a!r}")
        env[key] = value
    return env


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("a", help="binary A (e.g. the previous build)")
    parser.add_argument("b", help="binary B (e.g. this build)")
    parser.add_argument("--config", required=True)
    parser.add_argument("--pairs", type=int, default=5)
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")
    parser.add_argument("--env-a", action="append", default=[], metavar="KEY=VALUE")
    parser.add_argument("--env-b", action="append", default=[], metavar="KEY=VALUE")
    parser.add_argument("--set-b", dest="overrides_b", action="append", default=[], metavar="KEY=VALUE",
                        help="an override for side B only (the sides may then differ in their bits)")
    args = parser.parse_args()
    if args.pairs < 1:
        sys.exit(f"paired.py: --pairs must be at least 1, got {args.pairs}")
    env_a, env_b = environment(args.env_a), environment(args.env_b)
    walls = {"a": [], "b": []}
    # With --set-b each side is its own reference; otherwise both sides must give the first run's bits.
    reference, work = {}, {}
    for k in range(args.pairs):
        for side, binary, env, overrides in (("a", args.a, env_a, args.overrides),
                                             ("b", args.b, env_b, args.overrides + args.overrides_b)):
            wall, particle_steps, result = run(binary, args.config, overrides, env)
            key = side if args.overrides_b else "a"
            if key not in reference:
                reference[key], work[side] = result, particle_steps
            elif result != reference[key]:
                sys.exit(f"paired.py: pair {k + 1}, side {side.upper()} gave hardness/work/steps {result}, "
                         f"the first run {reference[key]}: not the same bits")
            work.setdefault(side, particle_steps)
            walls[side].append(wall)
            print(f"pair {k + 1} {side.upper()}: {wall:.3f} s", flush=True)
    ratios = [a / b for a, b in zip(walls["a"], walls["b"])]
    for side, binary in (("a", args.a), ("b", args.b)):
        m = statistics.median(walls[side])
        print(f"{side.upper()} {binary}: median {m:.3f} s, {work[side] / m:.3g} particle-steps/s (whole process)")
    same = "every run the same bits" if not args.overrides_b else "each side's runs the same bits"
    sides = "; ".join(f"{s.upper()}: hardness {r[0]!r} N, {r[2]} steps" for s, r in sorted(reference.items()))
    print(f"median paired ratio A/B {statistics.median(ratios):.3f} (min {min(ratios):.3f}, max {max(ratios):.3f}) "
          f"over {args.pairs} pairs; {same} ({sides})")


if __name__ == "__main__":
    main()
