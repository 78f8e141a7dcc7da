"""Reads the fbbase / fbrot / invK lines of instrumentation.patch (a SHREC
glasses run) and prints, per pair whose target has a rotation, the kept
map's error, the best composition of the map with one of the target's
refined involution candidates, and the mean of both.

Usage: python3 glasses.py glasses.err
"""
import collections
import sys

pairs = collections.OrderedDict()
for line in open(sys.argv[1]):
    if not line.startswith('DBG') or 'label=final' in line:
        continue
    t = line.split()
    d = dict(x.split('=', 1) for x in t[3:])
    pairs.setdefault((t[1], t[2]), []).append(d)
kept_total = best_total = 0.0
for pair, recs in pairs.items():
    kept = [r for r in recs if r['kept'] == 'true'][0]
    best = min(recs, key=lambda r: float(r['err']))
    kept_total += float(kept['err'])
    best_total += float(best['err'])
    print(' -> '.join(pair), 'kept', kept['label'], kept['err'], 'best', best['label'], best['err'],
          'orientation', best['orient'], 'involution score', best['self'], 'fb', best['fb'], 'kept fb', kept['fb'])
n = len(pairs)
print(f'{n} pairs: kept {kept_total / n:.3f}, best composition {best_total / n:.3f}')
