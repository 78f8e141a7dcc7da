"""Reads the stderr of `shapematch bench` built with instrumentation.patch
and prints how often each measure prefers the better of the two maps the
orientation fit compares, and the simulated effect of two alternative rules."""
import re
import sys
from collections import OrderedDict


def values(line):
    return {k: float(v) for k, v in re.findall(r"(\w+)=(-?[\d.]+|NaN)", line)}


def comparisons(path):
    """(pair, final error, map measures, fitted map measures), one per run."""
    rows, pending = [], []
    for line in open(path).read().splitlines():
        if line.startswith("DBG"):
            pending.append(line)
        elif line.startswith("["):
            m = re.match(r"\[\d+/\d+\] (\S+) -> (\S+): mean ([\d.]+)", line)
            if m:
                for a, b in zip(pending[0::2], pending[1::2]):
                    rows.append((f"{m[1]}->{m[2]}", float(m[3]), values(a), values(b)))
            pending = []
    return rows


rows = comparisons(sys.argv[1])
print(f"{len(rows)} runs reached the orientation fit")
higher_is_better = {"so10", "so40", "orient"}
decisive = [r for r in rows if abs(r[2]["err"] - r[3]["err"]) >= 0.05]
print(f"{len(decisive)} decisive (one map better by 0.05 or more), "
      f"{sum(r[3]['err'] < r[2]['err'] for r in decisive)} of them the fitted map")
for k in ["hm", "orient", "e1", "e2", "e4", "e8", "e32", "dist", "so10", "so40"]:
    usable = [r for r in decisive if k in r[2]]
    if not usable:
        continue
    sign = 1 if k in higher_is_better else -1
    right = sum((sign * (b[k] - a[k]) > 0) == (b["err"] < a["err"]) for _, _, a, b in usable)
    print(f"  {k:6s} prefers the better map in {right} of {len(usable)}")

rules = {
    "current": lambda a, b: b["orient"] >= a["orient"] - 0.1 and b["e1"] < a["e1"] and b["dist"] < a["dist"],
    "mean curvature": lambda a, b: b["orient"] >= a["orient"] - 0.1 and b["hm"] < a["hm"] and b["dist"] < a["dist"],
}


def by(key):
    return lambda runs: min(runs, key=lambda m: m[key])


def distortion_veto(x):
    def choose(runs):
        lowest = min(m["dist"] for m in runs)
        return min((m for m in runs if m["dist"] <= x * lowest), key=lambda m: m["e1"])
    return choose


pairs = OrderedDict()
for name, _, a, b in rows:
    pairs.setdefault(name, []).append((a, b))


def total(rule, choose):
    out = {}
    for name, runs in pairs.items():
        out[name] = choose([b if rule(a, b) else a for a, b in runs])["err"]
    return out


base = total(rules["current"], by("e1"))
for label, rule, choose in [
    ("mean curvature rule, restarts by mean curvature", rules["mean curvature"], by("hm")),
    ("current rule, restarts by energy under a 1.25 x distortion veto", rules["current"], distortion_veto(1.25)),
]:
    other = total(rule, choose)
    delta = sum(other.values()) - sum(base.values())
    moved = [f"{n} {base[n]:.3f} -> {other[n]:.3f}" for n in pairs if abs(other[n] - base[n]) > 0.02]
    print(f"{label}: sum of pair errors {delta:+.3f} ({delta / 69:+.4f} on 69 pairs); " + ", ".join(moved))
