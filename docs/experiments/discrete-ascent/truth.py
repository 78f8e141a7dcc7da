"""TRUTHSCORE lines per pair: tensor score of the true assignment against the found one."""
import re, sys
err, runs = sys.argv[1], sys.argv[2]
kept = {}
for l in list(open(runs))[1:]:
    x = l.rstrip('\n').split('\t'); kept[(x[0], x[1])] = x[-1]
mean = {}
cur = []
rows = []
for l in open(err):
    m = re.match(r'TRUTHSCORE seed=(\d+) true=([\d.]+) found=([\d.]+) agree=(\d+)/(\d+) gap=([\d.]+)', l)
    if m:
        cur.append(m.groups()); continue
    m = re.match(r'\[\d+/\d+\] (\S+) -> (\S+): mean ([0-9.]+)', l)
    if m:
        rows.append((m[1], m[2], float(m[3]), cur)); cur = []
n_true_higher = 0; n = 0
for s, t, e, runs_ in rows:
    k = kept.get((s, t))
    for seed, tr, fo, ag, n1, gap in runs_:
        if seed != k: continue
        tr, fo = float(tr), float(fo)
        n += 1; n_true_higher += tr > fo
        if e > 0.1 or int(ag) < 20:
            print(f'{s} -> {t} err {e:.3f} seed {seed}: true {tr:.2f} found {fo:.2f} ratio {tr/fo:.3f} agree {ag}/{n1} gap {float(gap):.3f}')
print(n, 'kept runs; true assignment scores higher in', n_true_higher)
