"""Reads the stderr of an instrumented SCAPE bench run (see README.md) and
prints, per run of each pair, the chirality correlation of the sparse
matches before and after trilateration with the dense maps' errors, then
counts of runs by the signs of the two correlations."""
import collections
import sys

pairs = collections.OrderedDict()
sparse = []
for line in open(sys.argv[1]):
    if line.startswith('SPARSE') and 'chi_pairs=' in line:
        sparse.append(dict(x.split('=') for x in line.split()[1:]))
    elif line.startswith('['):
        sparse = []
    elif line.startswith('DBG'):
        t = line.split()
        kv = dict(x.split('=', 1) for x in t[3:])
        p = pairs.setdefault((t[1], t[2]), {'sparse': sparse, 'runs': collections.defaultdict(dict)})
        p['runs'][int(kv['run'])][kv['label']] = kv

rows = []
for (src, tgt), p in pairs.items():
    for r, labels in sorted(p['runs'].items()):
        final = [k for k in labels if k.startswith('final')]
        if not final or r >= len(p['sparse']):
            continue
        fin, ini, sp = labels[final[0]], labels['initial'], p['sparse'][r]
        rows.append(dict(pair=f'{src} -> {tgt}', run=r, chi_pairs=float(sp['chi_pairs']),
                         chi_refined=float(sp['chi_refined']), initial=float(ini['err']),
                         initial_refl=float(ini['refl']), initial_orient=float(ini['orient']),
                         final=float(fin['err']), final_refl=float(fin['refl']),
                         kept=fin['kept'] == 'true', origin=final[0][6:]))
for x in rows:
    print(f"{x['pair']} run {x['run']}: chirality pairs {x['chi_pairs']:+.2f} refined {x['chi_refined']:+.2f}; "
          f"initial map {x['initial']:.3f} (refl. {x['initial_refl']:.3f}, orientation {x['initial_orient']:+.2f}); "
          f"final {x['final']:.3f} (refl. {x['final_refl']:.3f}) {x['origin']}{' kept' if x['kept'] else ''}")
print()
print(f"{len(rows)} runs of {len(pairs)} pairs")
classes = collections.OrderedDict()
for x in rows:
    key = ('pairs +' if x['chi_pairs'] > 0 else 'pairs -') + (', refined +' if x['chi_refined'] > 0 else ', refined -')
    classes.setdefault(key, []).append(x)
print('| chirality correlation | runs | initial map: mean error | with reflection | orientation score | final map: mean error |')
print('|---|---:|---:|---:|---:|---:|')
for key, xs in classes.items():
    n = len(xs)
    mean = lambda f: sum(x[f] for x in xs) / n
    print(f"| {key} | {n} | {mean('initial'):.3f} | {mean('initial_refl'):.3f} | {mean('initial_orient'):+.2f} | {mean('final'):.3f} |")
neg = [x for x in rows if x['chi_refined'] < 0]
mirrored = [x for x in neg if x['initial'] > 0.3 and x['initial_refl'] < 0.15]
front_back = [x for x in neg if x['initial'] < 0.15 and x['initial_refl'] < 0.15]
print()
print(f"refined correlation negative: {len(neg)} runs; initial map mirrored left-right "
      f"(error > 0.3, with reflection < 0.15): {len(mirrored)}, final mean {sum(x['final'] for x in mirrored) / max(len(mirrored), 1):.3f}; "
      f"front and back swapped (both errors < 0.15): {len(front_back)}, final mean {sum(x['final'] for x in front_back) / max(len(front_back), 1):.3f}")

# The front-back swapped runs in detail: what the repair made of them, and
# the orientation fit's map where the stage built one.
print()
print('| pair | run | initial map | repaired map (correspondences mirrored) | orientation fit | final map | kept |')
print('|---|---:|---:|---:|---:|---:|---|')
for x in front_back:
    src, tgt = x['pair'].split(' -> ')
    labels = pairs[(src, tgt)]['runs'][x['run']]
    repaired = [k for k in labels if k.startswith('repaired')]
    rep = f"{float(labels[repaired[0]]['err']):.3f} ({repaired[0][8:]})" if repaired else '-'
    fit = f"{float(labels['fit']['err']):.3f}" if 'fit' in labels else '-'
    print(f"| {x['pair']} | {x['run']} | {x['initial']:.3f} | {rep} | {fit} | {x['final']:.3f} | {'yes' if x['kept'] else ''} |")
kept_fb = [x for x in front_back if x['kept']]
print(f"kept: {len(kept_fb)} of {len(front_back)}; their final mean {sum(x['final'] for x in kept_fb) / max(len(kept_fb), 1):.3f}, "
      f"initial mean {sum(x['initial'] for x in kept_fb) / max(len(kept_fb), 1):.3f}")

# Within each reversing run that built both: does a measure prefer the
# right one of the repair's map and the orientation fit's map?
print()
measures = ['orient', 'energy', 'near', 'mid', 'all', 'fb', 'hk4', 'hk16']
print('| runs | built both | ' + ' | '.join(measures) + ' |')
print('|---|---:|' + '---:|' * len(measures))
for name, group in [('mirrored left-right', mirrored), ('front and back swapped', front_back)]:
    right = {k: 0 for k in measures}
    both = 0
    for x in group:
        src, tgt = x['pair'].split(' -> ')
        labels = pairs[(src, tgt)]['runs'][x['run']]
        repaired = [k for k in labels if k.startswith('repaired')]
        if 'fit' not in labels or not repaired:
            continue
        fit, rep = labels['fit'], labels[repaired[0]]
        both += 1
        fit_is_right = float(fit['err']) < float(rep['err'])
        for k in measures:
            a, b = float(fit[k]), float(rep[k])
            prefers_fit = a > b if k == 'orient' else a < b
            right[k] += prefers_fit == fit_is_right
    print(f'| {name} | {both} | ' + ' | '.join(str(right[k]) for k in measures) + ' |')
