"""What the orientation fit and the restart choice would keep with the
energy near the extremities (NE) in place of the whole energy, read off the
dumped candidates. python3 simulate.py OUT.json [NE_KEY]."""
import json,sys,statistics
from analyse import runs_of
d=json.load(open(sys.argv[1]))
NE=sys.argv[2] if len(sys.argv)>2 else 'E0r0.2'
MARGIN=0.1
def final_of(run,fitrule):
    fin=[r for r in run if r['tag'].startswith('final')][0]
    fit=[r for r in run if r['tag']=='fit']
    if fitrule=='cur' or not fit or fin['tag']=='final-OrientationFit': return fin
    F=fit[0]
    # the map before the fit: final (not the fit)
    ok=F['orient']>=fin['orient']-MARGIN and F[NE]<fin[NE]
    if fitrule=='ne+dist': ok=ok and F['distortion']<fin['distortion']
    if fitrule=='ne|old': ok=ok or (F['orient']>=fin['orient']-MARGIN and F['energy']<fin['energy'] and F['distortion']<fin['distortion'])
    return F if ok else fin
for fitrule in ['cur','ne+dist','ne','ne|old']:
  for choice in ['energy',NE]:
    errs=[];changed=[]
    for pair,rs in d.items():
        runs=runs_of(rs)
        finals=[final_of(run,fitrule) for run in runs]
        base=min((final_of(run,'cur') for run in runs),key=lambda r:r['energy'])
        k=min(finals,key=lambda r:r[choice])
        errs.append(k['err'])
        if abs(k['err']-base['err'])>0.02: changed.append(f"{pair} {base['err']:.3f}->{k['err']:.3f}")
    print(f"{fitrule:8s} {choice:7s} mean {statistics.mean(errs):.4f}  >0.1: {sum(e>0.1 for e in errs)}  n={len(errs)}  ", '; '.join(changed))
