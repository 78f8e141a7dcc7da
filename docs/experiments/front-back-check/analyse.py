"""Reads the DBG lines of instrumentation.patch (bench's stderr) and prints
the average plain error of the map each rule keeps, over all files given:

  kept              the map bench kept (lowest heat kernel energy)
  oracle-all        the best of the restarts' maps and their rotations
  kept+rot(X<m)     the kept map, or its rotation if its energy X is below
                    m times the kept map's (X: hm = front-back energy, the
                    share of the area in front of the tangent planes; hs =
                    the signed variant, mean height above the plane)
  X-all, X-base     the lowest X among all maps / among the restarts' maps

then the rotations taken at m = 1, and per file the ratios X(rotation) /
X(kept) of hm, sorted, marked + / - / = where the rotation's error is lower
by more than 0.05 / higher by more than 0.05 / neither.

Usage: python3 analyse.py bench-stderr.txt [...]
"""
import collections, sys
pairs = collections.OrderedDict()
for f in sys.argv[1:]:
    for line in open(f):
        if not line.startswith('DBG '): continue
        t = line.split(); d = dict(kv.split('=') for kv in t[3:])
        rec = {k: (v if k in ('origin', 'kept') else float(v)) for k, v in d.items()}
        pairs.setdefault((f, t[1], t[2]), []).append(rec)
res = collections.defaultdict(list); log = collections.defaultdict(list)
for key, runs in pairs.items():
    base, rot = [], {}
    for x in runs:
        if x['origin'] == 'Rotated': rot[len(base)-1] = x
        else: base.append(x)
    k = [i for i, x in enumerate(base) if x['kept'] == 'true'][0]
    kept = base[k]
    res['kept'].append(kept['err'])
    res['oracle-all'].append(min(x['err'] for x in runs))
    for c in ('hm', 'hs'):
        if c not in kept: continue
        for m in (1.0, 0.95, 0.9, 0.8):
            a = rot[k] if k in rot and rot[k][c] < m*kept[c] else kept
            res[f'kept+rot({c}<{m})'].append(a['err'])
            if a is not kept and m == 1.0: log[c].append((key[1:], kept['err'], a['err'], kept[c], a[c]))
        res[f'{c}-all'].append(min(runs, key=lambda x: x[c])['err'])
        res[f'{c}-base'].append(min(base, key=lambda x: x[c])['err'])
for r, v in res.items(): print(f'{r:20s} {sum(v)/len(v):.4f} ({len(v)})')
for c, l in log.items():
    print(c, 'rotations taken:')
    for k, a, b, x, y in l: print('  ', k, f'{a:.3f} -> {b:.3f}  {x:.3f} -> {y:.3f}')

for f in sys.argv[1:]:
    ratios = []
    for key, runs in pairs.items():
        if key[0] != f: continue
        base, rot = [], {}
        for x in runs:
            if x['origin'] == 'Rotated': rot[len(base)-1] = x
            else: base.append(x)
        k = [i for i, x in enumerate(base) if x['kept'] == 'true'][0]
        if k in rot:
            e0, e1 = base[k]['err'], rot[k]['err']
            mark = '+' if e1 < e0 - 0.05 else '-' if e1 > e0 + 0.05 else '='
            ratios.append((rot[k]['hm'] / base[k]['hm'], mark))
    print(f, ' '.join(f'{r:.3f}({m})' for r, m in sorted(ratios)))
