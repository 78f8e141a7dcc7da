"""Fits a weighted sum of the measures (each relative to the pair's best)
by coordinate search on the first half of the SCAPE pairs and applies it to
the second half: whether a combined rule that picks among the candidates
generalises.

Usage: python3 fit_rule.py scape.err
"""
import sys

from analyse import kept, load

KEYS = ['orient', 'energy', 'near', 'mid', 'all', 'fb', 'hk4', 'hk16']


def features(r, recs):
    out = []
    for k in KEYS:
        values = [x[k] for x in recs]
        out.append(max(values) - r[k] if k == 'orient' else r[k] / min(values) - 1.0)
    return out


def mean_error(weights, data):
    return sum(
        min(recs, key=lambda r: sum(w * f for w, f in zip(weights, features(r, recs))))['err']
        for _, recs in data
    ) / len(data)


def current(data):
    return sum(kept(recs)['err'] for _, recs in data) / len(data)


pairs = list(load(sys.argv[1]).items())
train, test = pairs[: len(pairs) // 2], pairs[len(pairs) // 2:]
weights = [1, 1, 1, 0, 0, 0, 0, 0]
best = mean_error(weights, train)
for _ in range(4):
    for i in range(len(KEYS)):
        for g in [0, 0.25, 0.5, 1, 2, 4, 8]:
            w = list(weights)
            w[i] = g
            if any(w):
                e = mean_error(w, train)
                if e < best - 1e-9:
                    best, weights = e, w
print('weights', dict(zip(KEYS, weights)))
print(f'pairs 1-{len(train)}: kept {current(train):.4f}, rule {mean_error(weights, train):.4f}')
print(f'pairs {len(train) + 1}-{len(pairs)}: kept {current(test):.4f}, rule {mean_error(weights, test):.4f}')
