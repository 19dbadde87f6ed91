#!/usr/bin/env python3
"""The two verification rules of `pelletcal calibrate`, simulated: how often each one verifies,
how many runs it takes, and how often it certifies a point outside its band.

A stand-in for the paper campaign (docs/calibrate.md, "Several rounds"): two matched responses
whose pellets scatter by 11 % and 8.5 % (correlated 0.45, the 146-sphere pellet's figures),
a +-5 % band, batches of 30 pellets up to 120, 4 rounds, 90 runs of design and level pellets in
round 1, a round-1 miss drawn with a 3 % SD per response, and secant steps that move by the
pellets' measured delta with a 20 % error in the slope and a 0.5 % floor. The rules follow
optimize/calibration/src/campaign.cpp: sequential looks with Student t intervals, the futility
stop, and either

  confirm  the round's verification (95 % per look) screens, fresh pellets confirm (each look at
           1 - 0.05 / 4) and decide; a failed confirmation goes on to the next round;
  spend    the round's own pellets decide, every look at 1 - 0.05 / (4 rounds x 4 looks).

With `futility_power` > 0 a batch also ends when the conditional power falls below it
(ConditionalPower in campaign.cpp). The edge case fixes the first response's true delta at +5 %
(the band's edge) in every round: every verified campaign is then a false certification.

    /usr/bin/python3 experiments/paper/verification_rules.py --campaigns 1000 --seed 1
    /usr/bin/python3 experiments/paper/verification_rules.py --replicates 60 --max-rounds 3 --rules confirm:0,spend:0

Needs numpy and scipy.
"""
import argparse

import numpy as np
from scipy import stats

SCATTER = np.array([0.11, 0.085])
CORRELATION = 0.45
TOLERANCE = 0.05
BATCH, CAP, ROUNDS = 30, 120, 4
LOOKS = -(-CAP // BATCH)
ROUND_ONE_RUNS = 90  # 15 design points x 4 common packings + 30 level pellets


class Pellets:
    def __init__(self, rng):
        self.rng = rng
        self.factor = np.linalg.cholesky(np.array([[1.0, CORRELATION], [CORRELATION, 1.0]]))

    def draw(self, delta, n):
        """n pellets' relative deltas (simulated / measured - 1) at a point whose true delta is `delta`."""
        z = self.rng.standard_normal((n, 2)) @ self.factor.T
        return (1.0 + delta) * (1.0 + SCATTER * z) - 1.0


def half_width(x, confidence):
    n = len(x)
    return stats.t.ppf(0.5 * (1.0 + confidence), n - 1) * x.std(0, ddof=1) / np.sqrt(n)


def conditional_power(x, confidence):
    """ConditionalPower of campaign.cpp, multiplied over the responses."""
    n = len(x)
    m, s = x.mean(0), x.std(0, ddof=1)
    band = TOLERANCE - stats.t.ppf(0.5 * (1.0 + confidence), CAP - 1) * s / np.sqrt(CAP)
    spread = s * np.sqrt(CAP - n) / CAP
    p = stats.norm.cdf((band - m) / spread) - stats.norm.cdf((-band - m) / spread)
    return float(np.prod(np.where(band > 0, p, 0.0)))


def sequential(pellets, delta, confidence, power=0.0):
    """Batches until every interval is inside or one is outside the band, the cap, or futility
    (the interval rule, and with power > 0 the conditional-power rule)."""
    x = pellets.draw(delta, BATCH)
    while True:
        m, h = x.mean(0), half_width(x, confidence)
        if np.all((m - h >= -TOLERANCE) & (m + h <= TOLERANCE)):
            return True, x
        if np.any((m - h > TOLERANCE) | (m + h < -TOLERANCE)) or len(x) >= CAP:
            return False, x
        cap_half = stats.t.ppf(0.5 * (1.0 + confidence), CAP - 1) * x.std(0, ddof=1) / np.sqrt(CAP)
        band = TOLERANCE - cap_half
        if np.any((band <= 0) | (m - h > band) | (m + h < -band)):  # CannotBeCertified
            return False, x
        if power > 0 and conditional_power(x, confidence) < power:
            return False, x
        x = np.vstack([x, pellets.draw(delta, BATCH)])


def campaign(rule, pellets, rng, edge, power=0.0):
    delta = np.array([TOLERANCE, 0.0]) if edge else 0.03 * rng.standard_normal(2)
    runs = ROUND_ONE_RUNS
    for _ in range(ROUNDS):
        if rule == "spend":
            passed, x = sequential(pellets, delta, 1.0 - 0.05 / (ROUNDS * LOOKS), power)
            runs += len(x)
            if passed:
                return True, runs
        else:
            passed, x = sequential(pellets, delta, 0.95, power)
            runs += len(x)
            if passed:
                confirmed, c = sequential(pellets, delta, 1.0 - 0.05 / LOOKS, power)
                runs += len(c)
                if confirmed:
                    return True, runs
                x = np.vstack([x, c])
        if not edge:
            delta = delta - x.mean(0) * (1.0 + 0.2 * rng.standard_normal(2)) + 0.005 * rng.standard_normal(2)
    return False, runs


def main():
    global BATCH, CAP, ROUNDS, LOOKS
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--campaigns", type=int, default=1000)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--replicates", type=int, default=BATCH, help="pellets per batch (the first look's too)")
    p.add_argument("--max-replicates", type=int, default=CAP)
    p.add_argument("--max-rounds", type=int, default=ROUNDS)
    p.add_argument("--rules", default="confirm:0,spend:0,confirm:0.2,spend:0.1,spend:0.2,spend:0.3",
                   help="RULE:FUTILITY_POWER,... to simulate")
    args = p.parse_args()
    BATCH, CAP, ROUNDS = args.replicates, args.max_replicates, args.max_rounds
    LOOKS = -(-CAP // BATCH)
    print(f"batches of {BATCH} up to {CAP} pellets ({LOOKS} looks), {ROUNDS} rounds")
    print(f"{args.campaigns} simulated moisture contents per rule and case (seed {args.seed})")
    print(f"{'rule':8} {'futility_power':>14} {'verified':>9} {'mean runs':>10} {'p90 runs':>9} "
          f"{'false certifications at the edge':>34}")
    for rule, power in ((r, float(g)) for r, _, g in (item.partition(":") for item in args.rules.split(","))):
        rng = np.random.default_rng(args.seed)
        pellets = Pellets(rng)
        results = [campaign(rule, pellets, rng, False, power) for _ in range(args.campaigns)]
        at_edge = [campaign(rule, pellets, rng, True, power)[0] for _ in range(args.campaigns)]
        verified = np.mean([v for v, _ in results])
        runs = np.array([r for _, r in results])
        false_rate = np.mean(at_edge)
        se = np.sqrt(max(false_rate * (1 - false_rate), 1e-12) / args.campaigns)
        print(f"{rule:8} {power:14.1f} {verified:9.3f} {runs.mean():10.0f} {np.percentile(runs, 90):9.0f} "
              f"{100 * false_rate:27.2f} % +- {100 * se:.2f}")


if __name__ == "__main__":
    main()
