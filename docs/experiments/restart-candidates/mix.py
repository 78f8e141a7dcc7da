"""Two instrumented runs of one set (DBG lines of instrumentation.patch),
the default's and one with SC_NO_EXTREMITIES=1: the average error of the
map each rule keeps per pair (the kept map of either run, the lower heat
kernel or mean curvature energy of the two, an oracle).

Usage: python3 mix.py default.err without-extremities.err
"""
import sys, collections
def load(f):
    pairs = collections.OrderedDict()
    for line in open(f):
        if not line.startswith('DBG '): continue
        t = line.split(); d = dict(kv.split('=') for kv in t[3:])
        if d['origin'] == 'Rotated': continue
        pairs.setdefault((t[1], t[2]), []).append({'err': float(d['err']), 'energy': float(d['energy']), 'hm': float(d['hm']), 'kept': d['kept']})
    return pairs
a, b = load(sys.argv[1]), load(sys.argv[2])
keys = [k for k in a if k in b]
res = collections.defaultdict(float)
for k in keys:
    ka = [x for x in a[k] if x['kept'] == 'true'][0]; kb = [x for x in b[k] if x['kept'] == 'true'][0]
    res['with (kept)'] += ka['err']; res['without (kept)'] += kb['err']
    res['lower energy of the two kept'] += min((ka, kb), key=lambda x: x['energy'])['err']
    res['lower hm of the two kept'] += min((ka, kb), key=lambda x: x['hm'])['err']
    res['lowest energy of all six'] += min(a[k] + b[k], key=lambda x: x['energy'])['err']
    res['oracle of the two kept'] += min(ka['err'], kb['err'])
for name, v in res.items(): print(f"{name:32s} {v/len(keys):.4f}  ({len(keys)} pairs)")
