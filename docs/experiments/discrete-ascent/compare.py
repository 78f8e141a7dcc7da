"""Per-pair comparison of two bench runs: their pairs.tsv files (or the
progress lines on stderr, "[i/n] s -> t: mean x"), on the pairs both have."""
import re
import sys
def load(f):
    d = {}
    for l in open(f):
        m = re.match(r'\[\d+/\d+\] (\S+) -> (\S+): mean ([0-9.]+)', l)
        if m: d[(m[1], m[2])] = float(m[3])
    if not d:  # pairs.tsv
        for l in list(open(f))[1:]:
            x = l.split('\t'); d[(x[0], x[1])] = float(x[3])
    return d
base, cand = load(sys.argv[1]), load(sys.argv[2])
keys = [k for k in cand if k in base]
n = len(keys)
print(n, 'pairs: base %.4f cand %.4f' % (sum(base[k] for k in keys)/n, sum(cand[k] for k in keys)/n),
      'better', sum(cand[k] < base[k]-0.05 for k in keys), 'worse', sum(cand[k] > base[k]+0.05 for k in keys))
for k in keys:
    if abs(cand[k]-base[k]) > 0.05: print('  ', k, '%.3f -> %.3f' % (base[k], cand[k]))
