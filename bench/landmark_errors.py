"""Per-landmark errors of a `shapematch bench` run against a stored method.

Reads OUT/samples.tsv of a set evaluated at the landmarks (Humans, Animals,
SHREC) and, for the same pairs, the plain `PerSampleErrors` of the stored
method's BenchResult files, and prints per landmark: the mean error of
ours and of the method, and in how many pairs each is above 0.25.

Usage:
    python3 bench/landmark_errors.py OUT RESULTS_DIR [--method BlendedMap] [--names FILE.info] [--theirs-at 5,7]

RESULTS_DIR is the set's `Results/Results_Corr_<Set>` folder; FILE.info (for
example `Data/TOSCA/Corrs/cat.info`) names the landmarks. `--theirs-at`
also prints our average with the method's errors at those landmarks in
place of ours (what the set would score if we were as good as the method
there).
"""
import argparse
import collections
import os
import re

parser = argparse.ArgumentParser()
parser.add_argument('out')
parser.add_argument('results')
parser.add_argument('--method', default='BlendedMap')
parser.add_argument('--names')
parser.add_argument('--theirs-at', default='')
args = parser.parse_args()

names = {}
if args.names:
    for line in open(args.names):
        if ':' in line:
            index, name = line.split(':', 1)
            names[int(index)] = name.strip()

ours = collections.defaultdict(dict)
with open(os.path.join(args.out, 'samples.tsv')) as f:
    next(f)
    for line in f:
        source, target, sample, _, error = line.rstrip('\n').split('\t')
        ours[(source, target)][int(sample)] = float(error)

theirs = {}
for source, target in ours:
    path = os.path.join(args.results, f'BenchResult_{args.method}_{source}_to_{target}.txt')
    text = open(path).read()
    block = re.search(r'Stats:.*?PerSampleErrors\s*\[([^\]]*)\]', text, re.S)
    theirs[(source, target)] = [float(x) for x in block.group(1).split(',')]

landmarks = sorted({k for errors in ours.values() for k in errors})
print(f'{len(ours)} pairs')
print(f'| landmark | ours: mean | ours: pairs > 0.25 | {args.method}: mean | {args.method}: pairs > 0.25 | name |')
print('|---:|---:|---:|---:|---:|---|')
for k in landmarks:
    a = [errors[k] for errors in ours.values()]
    b = [theirs[pair][k] for pair in ours]
    print(f'| {k} | {sum(a) / len(a):.3f} | {sum(x > 0.25 for x in a)} | '
          f'{sum(b) / len(b):.3f} | {sum(x > 0.25 for x in b)} | {names.get(k, "")} |')

mean = lambda values: sum(values) / len(values)
print(f'\naverage error: ours {mean([mean(list(e.values())) for e in ours.values()]):.4f}, '
      f'{args.method} {mean([mean(e) for e in theirs.values()]):.4f}')
if args.theirs_at:
    at = {int(k) for k in args.theirs_at.split(',')}
    mixed = [mean([theirs[pair][k] if k in at else e for k, e in errors.items()])
             for pair, errors in ours.items()]
    print(f'ours with {args.method}\'s errors at landmarks {sorted(at)}: {mean(mixed):.4f}')
