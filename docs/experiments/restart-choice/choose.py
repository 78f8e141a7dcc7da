"""Replays the choice among restarts with other rules.

Reads runs of `shapematch bench` made with the instrumentation patch,
`restarts = 1` and seeds 0, 1, 2 (one run per pair and seed, all with the
shuffles of the seed-0 run): each DIR holds the run's pairs.tsv and LOG its
stderr, whose `DBG` lines give every finished map's coverage, near-pair
distortion, heat kernel energy, energy near the extremities and
orientation score, one line per pair in the order of pairs.tsv. Prints,
for each rule, the average plain error and average maximum error of the
maps it keeps over the first SUBSET pairs, the others, and all.

With `--check OUT...` (the pairs.tsv and runs.tsv of the set's ordinary
run with three restarts), first checks that the coverage rule keeps, pair
by pair, the run the ordinary run kept (same seed, same error): the replay
then gives what the bench would.

Usage:
    python3 choose.py --subset 12 DIR0 LOG0 DIR1 LOG1 DIR2 LOG2 [--check OUT...]
"""
import argparse
import os

parser = argparse.ArgumentParser()
parser.add_argument('runs', nargs='+', help='DIR LOG pairs, one per seed')
parser.add_argument('--subset', type=int, default=12)
parser.add_argument('--check', nargs='*', default=[])
args = parser.parse_args()


def rows(path):
    return [line.split('\t') for line in open(path).read().splitlines()[1:]]


seeds = range(len(args.runs) // 2)
runs = {}
for seed in seeds:
    out, log = args.runs[2 * seed], args.runs[2 * seed + 1]
    pairs = rows(os.path.join(out, 'pairs.tsv'))
    lines = [l.split() for l in open(log) if l.startswith('DBG')]
    assert len(lines) == len(pairs), (out, len(lines), len(pairs))
    for k, (p, w) in enumerate(zip(pairs, lines)):
        run = runs.setdefault(k, {'pair': (p[0], p[1])})
        assert run['pair'] == (p[0], p[1]), (out, k)
        run[seed] = {
            'mean': float(p[3]), 'max': float(p[4]),
            'coverage': float(w[5]), 'distortion': float(w[7]),
            'energy': float(w[9]), 'extremity_energy': float(w[11]),
            'orientation': float(w[13]),
        }


def largest(key, weight=None):
    def rule(run):
        def value(s):
            v = run[s][key]
            return v + weight * run[s]['orientation'] if weight else v
        return max(seeds, key=value)
    return rule


def smallest(key):
    return lambda run: min(seeds, key=lambda s: run[s][key])


rules = [
    ('seed 0', lambda run: 0),
    ('largest coverage (the rule)', largest('coverage')),
    ('lowest heat kernel energy', smallest('energy')),
    ('lowest energy near the extremities', smallest('extremity_energy')),
    ('lowest near-pair distortion', smallest('distortion')),
    ('highest orientation score', largest('orientation')),
]
rules += [(f'coverage + {w} x orientation', largest('coverage', w))
          for w in (0.5, 1, 2, 5)]
rules += [
    ('lowest error (an oracle)', smallest('mean')),
    ('lowest maximum error (an oracle)', smallest('max')),
]

if args.check:
    kept = {}
    for out in args.check:
        for p, r in zip(rows(os.path.join(out, 'pairs.tsv')),
                        rows(os.path.join(out, 'runs.tsv'))):
            kept[(p[0], p[1])] = (int(r[16]), float(p[3]))
    coverage = largest('coverage')
    differ = []
    for run in runs.values():
        seed, mean = kept[run['pair']]
        chosen = coverage(run)
        if seed != chosen or abs(mean - run[chosen]['mean']) > 1e-5:
            differ.append(run['pair'])
    print(f'coverage rule against the ordinary run: {len(runs) - len(differ)} '
          f'of {len(runs)} pairs the same', *differ)

n = len(runs)
parts = [(f'pairs 1-{args.subset}', range(args.subset)),
         (f'pairs {args.subset + 1}-{n}', range(args.subset, n)),
         ('all', range(n))]
print('| keep per pair the run with | ' + ' | '.join(p for p, _ in parts) + ' |')
print('|---|' + '---:|' * len(parts))
for name, rule in rules:
    choices = [runs[k][rule(runs[k])] for k in range(n)]
    cells = []
    for _, ks in parts:
        chosen = [choices[k] for k in ks]
        cells.append('%.4f / %.3f' % (sum(c['mean'] for c in chosen) / len(ks),
                                      sum(c['max'] for c in chosen) / len(ks)))
    print(f'| {name} | ' + ' | '.join(cells) + ' |')
