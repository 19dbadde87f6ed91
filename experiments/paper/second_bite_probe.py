#!/usr/bin/env python3
"""What the second bite of a pellet is made of, on a few packings.

    second_bite_probe.py --base CONFIG [--m MOISTURE] [--jobs N] [--bin PELLETCAL] TAG FIRST-LAST [KEY=VALUE ...]

runs `pelletcal simulate` on packing seeds FIRST..LAST with the overrides, writes every run to
out/probes/TAG.jsonl and prints the means with 95 % half widths (1.96 sd / sqrt(n)) of hardness,
first-cycle work (area1), springiness and gumminess, against Table 1's axial row of MOISTURE when
given; the reload ratio rho = A2 / (H D2) (runs with D2 > 0); and the stationary-plate force over
the hardness at 25, 50, 75, 90 and 100 % of the first stroke.
"""
import json, math, os, statistics as st, subprocess, sys, tempfile
from concurrent.futures import ThreadPoolExecutor
args = sys.argv[1:]
jobs = 2; base = None; moist = None; binp = 'build/bin/pelletcal'
rest = []
i = 0
while i < len(args):
    if args[i] == '--jobs': jobs = int(args[i+1]); i += 2
    elif args[i] == '--base': base = args[i+1]; i += 2
    elif args[i] == '--m': moist = args[i+1]; i += 2
    elif args[i] == '--bin': binp = args[i+1]; i += 2
    else: rest.append(args[i]); i += 1
if base is None or len(rest) < 2: sys.exit(__doc__)
tag, seeds = rest[0], rest[1]
a, b = seeds.split('-') if '-' in seeds else (seeds, seeds)
seeds = list(range(int(a), int(b)+1))
sets = rest[2:]
def run(seed):
    cpath = os.path.join(tempfile.gettempdir(), f'second_bite_{os.getpid()}_{seed}.csv')
    cmd = [binp, 'simulate', '--config', base, '--format', 'json', '-q', '--set', f'pellet.seed={seed}', '--curve-csv', cpath, '--force']
    for s in sets: cmd += ['--set', s]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0: return {'seed': seed, 'error': r.stderr.strip()}
    d = json.loads(r.stdout); t = d['tpa']
    rows = [l.split(',') for l in open(cpath).read().splitlines()[2:]]
    os.remove(cpath)
    disp = [float(x[2]) for x in rows]; force = [float(x[4]) for x in rows]
    imax = 0
    for i in range(1, len(disp)):
        if disp[i] >= disp[imax]: imax = i
        elif disp[i] < disp[imax] - 1e-5: break
    dmax = disp[imax]
    def f_at(frac):
        target = frac * dmax
        for i in range(imax + 1):
            if disp[i] >= target: return force[i]
        return force[imax]
    shape = [f_at(x) / t['hardness_N'] for x in (0.25, 0.5, 0.75, 0.9)] + [force[imax] / t['hardness_N']]
    return {'seed': seed, 'H': t['hardness_N'], 'W': t['area1_mJ'], 'S': t['springiness_mm'], 'G': t['gumminess_N'],
            'A2': t['area2_mJ'], 'qs': d['quasi_static'].get('pass', None), 'broken': d['bonds_initial'] - d['bonds_final'],
            'bonds': d['bonds_initial'], 'wall': d['wall_s'], 'shape': shape, 'qsr': d['quasi_static'].get('reason', '')}
with ThreadPoolExecutor(jobs) as ex: res = list(ex.map(run, seeds))
os.makedirs('out/probes', exist_ok=True)
with open(f'out/probes/{tag}.jsonl', 'w') as f:
    f.write(json.dumps({'sets': sets, 'base': base}) + '\n')
    for r in res: f.write(json.dumps(r) + '\n')
meas = {}
for line in open('experiments/paper/table1_tpa_measured.csv').read().splitlines()[1:]:
    p = line.split(',')
    if p[0] == 'axial': meas[p[1]] = dict(H=float(p[2]), S=float(p[4]), G=float(p[6]), W=float(p[8]))
ok = [r for r in res if 'error' not in r]
errs = [r for r in res if 'error' in r]
def ms(v):
    m = st.mean(v); s = st.stdev(v) if len(v) > 1 else 0; return m, 1.96 * s / math.sqrt(len(v))
out = [f'{tag}: n={len(ok)} err={len(errs)} qs_fail={sum(1 for r in ok if not r["qs"])} broken={st.mean([r["broken"]/r["bonds"] for r in ok]):.2f} wall={st.mean([r["wall"] for r in ok]):.1f}s']
for k in ['H', 'W', 'S', 'G']:
    m, h = ms([r[k] for r in ok])
    s = f'  {k} {m:.3f}±{h:.3f}'
    if moist: t = meas[moist][k]; s += f' ({100*(m/t-1):+.1f}% ±{100*h/t:.1f})'
    out.append(s)
rho = [r['A2'] / (r['H'] * r['S']) for r in ok if r['S'] > 0]
m, h = ms(rho); out.append(f'  rho {m:.3f}±{h:.3f}  HW {st.mean([r["H"]/r["W"] for r in ok]):.3f}')
if moist:
    t = meas[moist]; out.append(f'  target rho {t["G"]/t["H"]*t["W"]/(t["H"]*t["S"]):.3f} HW {t["H"]/t["W"]:.3f}')
sh = [st.mean([r['shape'][k] for r in ok]) for k in range(5)]
out.append('  F/H at 25/50/75/90/100 % of stroke: ' + ' '.join(f'{x:.2f}' for x in sh))
for r in errs[:3]: out.append('  ERR ' + r['error'][:200])
for r in [r for r in ok if not r['qs']][:2]: out.append('  QS ' + r['qsr'][:200])
print('\n'.join(out))
