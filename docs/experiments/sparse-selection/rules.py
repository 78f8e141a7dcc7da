"""Reads the CANDX lines of candidates.patch (bench's stderr on SCAPE) and
prints, for the runs of seed 0 (or every seed with `all` as the second
argument), the mean plain error of the trilaterated sparse matches (no
flips allowed) and the fraction within 0.1 that each rule for choosing among
the held-match trials keeps: the plain or the ascended discretisation, or
both, chosen by the lowest distortion (the default's rule), the highest
tensor objective, or the lowest trilateration residual; `oracle` uses the
truth.

Usage: python3 rules.py bench-stderr.txt [0|all]
"""
import re, sys, collections
err = sys.argv[1]
pairs = []  # (s,t,final_err, runs: {seed: [cands]})
runs = collections.OrderedDict()
for l in open(err):
    m = re.match(r'CANDX seed=(\d+) tag=(\d+) kind=(\w+) dist=([\d.]+) score=([\d.]+) resid=([\d.]+) err=([\d.]+) w10=(\d+)/(\d+)', l)
    if m:
        g = m.groups()
        runs.setdefault(int(g[0]), []).append(dict(tag=int(g[1]), kind=g[2], dist=float(g[3]), score=float(g[4]), resid=float(g[5]), err=float(g[6]), w10=int(g[7]), n=int(g[8])))
        continue
    m = re.match(r'\[\d+/\d+\] (\S+) -> (\S+): mean ([0-9.]+)', l)
    if m:
        pairs.append((m[1], m[2], float(m[3]), runs)); runs = collections.OrderedDict()
rules = {
 'plain/min dist (default)': lambda c: min([x for x in c if x['kind']=='plain'], key=lambda x: x['dist']),
 'asc/min dist': lambda c: min([x for x in c if x['kind']=='asc'], key=lambda x: x['dist']),
 'both/min dist': lambda c: min(c, key=lambda x: (x['dist'], x['kind']!='plain')),
 'plain/max score': lambda c: max([x for x in c if x['kind']=='plain'], key=lambda x: x['score']),
 'asc/max score': lambda c: max([x for x in c if x['kind']=='asc'], key=lambda x: x['score']),
 'both/max score': lambda c: max(c, key=lambda x: x['score']),
 'both/min resid': lambda c: min(c, key=lambda x: x['resid']),
 'asc/min resid': lambda c: min([x for x in c if x['kind']=='asc'], key=lambda x: x['resid']),
 'both/min dist/score': lambda c: min(c, key=lambda x: x['dist']/x['score']),
 'oracle': lambda c: min(c, key=lambda x: x['err']),
}
seedsel = sys.argv[2] if len(sys.argv) > 2 else '0'
for name, rule in rules.items():
    tot = w = n = 0; bad = 0
    for s, t, e, rs in pairs:
        for seed, c in rs.items():
            if seedsel != 'all' and seed != int(seedsel): continue
            x = rule(c); tot += x['err']; w += x['w10']; n += x['n']; bad += x['err'] > 0.1
    k = sum(1 for s,t,e,rs in pairs for seed in rs if seedsel=='all' or seed==int(seedsel))
    print(f'{name:28s} runs {k} mean err {tot/max(k,1):.4f} within0.1 {w/max(n,1):.3f} runs>0.1 {bad}')
