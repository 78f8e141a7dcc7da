"""Reads the DBG lines of instrumentation.patch (bench's stderr) and prints,
per file set, the average plain error of the map each selection rule keeps.

Per pair the lines are the restarts' dense maps in run order, each followed
by its composition with the target's orientation-preserving self-map
(origin=Rotated) when one was found.

Rules:
  kept              the map bench kept (lowest heat kernel energy)
  oracle-base       the best of the restarts' maps (needs the truth)
  oracle-all        the best of those and their rotations (needs the truth)
  kept+rot(hm)      the kept map or its rotation, lower mean curvature energy
  kept+rot(hm<0.9)  the same, the rotation only if 10% lower
  hm-base           the restart with the lowest mean curvature energy
  hm-all            the lowest mean curvature energy of all maps

Usage: python3 analyse.py bench-stderr.txt [...]
"""
import collections
import sys

pairs = collections.OrderedDict()
agreement = {}
for f in sys.argv[1:]:
    for line in open(f):
        if line.startswith('DBG-MED '):
            t = line.split()
            agreement[(f, t[1], t[2])] = [float(kv.split('=')[1]) for kv in t[3:]]
        if not line.startswith('DBG '):
            continue
        t = line.split()
        d = dict(kv.split('=') for kv in t[3:])
        rec = {k: (v if k in ('origin', 'kept') else float(v)) for k, v in d.items()}
        pairs.setdefault((f, t[1], t[2]), []).append(rec)


def split(runs):
    base, rot = [], {}
    for x in runs:
        if x['origin'] == 'Rotated':
            rot[len(base) - 1] = x
        else:
            base.append(x)
    return base, rot


res = collections.defaultdict(list)
changed = []
for key, runs in pairs.items():
    base, rot = split(runs)
    k = [i for i, x in enumerate(base) if x['kept'] == 'true'][0]
    kept = base[k]
    res['kept'].append(kept['err'])
    res['oracle-base'].append(min(x['err'] for x in base))
    res['oracle-all'].append(min(x['err'] for x in runs))
    a = rot[k] if k in rot and rot[k]['hm'] < kept['hm'] else kept
    res['kept+rot(hm)'].append(a['err'])
    a2 = rot[k] if k in rot and rot[k]['hm'] < 0.9 * kept['hm'] else kept
    res['kept+rot(hm<0.9)'].append(a2['err'])
    res['hm-base'].append(min(base, key=lambda x: x['hm'])['err'])
    res['hm-all'].append(min(runs, key=lambda x: x['hm'])['err'])
    if key in agreement and len(base) == 3:
        d01, d02, d12 = agreement[key]
        dist = {(0, 1): d01, (0, 2): d02, (1, 2): d12}
        d = lambda i, j: dist[(min(i, j), max(i, j))]
        sums = [sum(d(i, j) for j in range(3) if j != i) for i in range(3)]
        res['medoid'].append(base[sums.index(min(sums))]['err'])
        (i, j), dij = min(dist.items(), key=lambda kv: kv[1])
        pick = min((base[i], base[j]), key=lambda x: x['energy'])
        res['closest-pair'].append(pick['err'])
        others = [v for kv, v in dist.items() if kv != (i, j)]
        res['clear-majority'].append(pick['err'] if dij < 0.5 * min(others) else kept['err'])
    if a is not kept:
        changed.append((key[1], key[2], kept['err'], a['err'], kept['hm'], a['hm']))
for name, v in res.items():
    print(f"{name:18s} {sum(v) / len(v):.4f}  (pairs {len(v)})")
print("pairs with an orientation-preserving self-map found:",
      sum(1 for r in pairs.values() if any(x['origin'] == 'Rotated' for x in r)))
print("rotation taken by kept+rot(hm):")
for c in changed:
    print("  %s -> %s  %.3f -> %.3f  hm %.2f -> %.2f" % c)
