"""Reads the DBG lines of instrumentation.patch (SCAPE) and prints the mean
error of the kept maps, of the best map of each pair (an oracle) and of
choosing per pair by each measure, and how often each measure prefers the
better of two maps of one pair (errors more than 0.05 apart).

Usage: python3 analyse.py scape.err
"""
import collections
import sys


def load(path):
    pairs = collections.OrderedDict()
    for line in open(path):
        if not line.startswith('DBG '):
            continue
        t = line.split()
        d = {'pair': (t[1], t[2])}
        for kv in t[3:]:
            k, v = kv.split('=', 1)
            try:
                d[k] = float(v)
            except ValueError:
                d[k] = v
        d['kept'] = d['kept'] == 'true'
        pairs.setdefault(d['pair'], []).append(d)
    return pairs


def kept(recs):
    finals = [r for r in recs if r['label'].startswith('final')]
    chosen = [r for r in finals if r['kept']]
    return chosen[0] if chosen else min(finals, key=lambda r: r['energy'])


MEASURES = ['energy', 'near', 'mid', 'all', 'fb', 'hk4', 'hk16']

if __name__ == '__main__':
    pairs = load(sys.argv[1])

    def pick(pool, key, margin=None):
        if margin is not None:
            top = max(r['orient'] for r in pool)
            pool = [r for r in pool if r['orient'] >= top - margin]
        return min(pool, key=lambda r: r[key])

    rules = collections.defaultdict(list)
    for recs in pairs.values():
        finals = [r for r in recs if r['label'].startswith('final')]
        rules['kept (the pipeline)'].append(kept(recs)['err'])
        rules['best of all candidates (oracle)'].append(min(r['err'] for r in recs))
        rules['best of the runs (oracle)'].append(min(r['err'] for r in finals))
        for key in MEASURES:
            rules[f'lowest {key}, all candidates'].append(pick(recs, key)['err'])
            rules[f'lowest {key}, orientation within 0.1'].append(pick(recs, key, 0.1)['err'])
            rules[f'lowest {key} among the runs'].append(pick(finals, key)['err'])
    n = len(pairs)
    for name, errors in rules.items():
        print(f'{name:42s} {sum(errors) / n:.4f}  ({n} pairs)')
    print('prefers the better of two maps of a pair (errors more than 0.05 apart):')
    for key in MEASURES + ['orient']:
        good = total = 0
        for recs in pairs.values():
            for i in range(len(recs)):
                for j in range(i + 1, len(recs)):
                    a, b = recs[i], recs[j]
                    if abs(a['err'] - b['err']) <= 0.05:
                        continue
                    better, worse = (a, b) if a['err'] < b['err'] else (b, a)
                    sign = -1 if key == 'orient' else 1
                    total += 1
                    good += sign * better[key] < sign * worse[key]
        print(f'  {key:8s} {good} of {total}')
