"""Runs that built both the mirror repair (R) and the orientation fit (F),
one of them right (error < 0.07) and the other wrong (> 0.1): which
measure prefers the right one. python3 repair_or_fit.py OUT.json [KEYS]."""
import json,sys
from analyse import runs_of
d=json.load(open(sys.argv[1]))
K=sys.argv[2:] or ['energy','E0r0.1','E0r0.2','E0r0.3','distortion']
print('pair run ini_err ini_or | R err  F err | '+' '.join(f'{k}:R/F' for k in K))
score={k:[0,0] for k in K}
for pair,rs in d.items():
    for i,run in enumerate(runs_of(rs)):
        R=[r for r in run if r['tag'].startswith('repaired')]; F=[r for r in run if r['tag']=='fit']
        if not R or not F: continue
        R,F=R[0],F[0]
        good=None
        if R['err']<0.07 and F['err']>0.1: good='R'
        if F['err']<0.07 and R['err']>0.1: good='F'
        s=[]
        for k in K:
            pick='R' if R[k]<F[k] else 'F'
            if good: score[k][pick==good]+=1
            s.append(f"{R[k]:.3f}/{F[k]:.3f}{'' if not good else ('+' if pick==good else '-')}")
        print(pair,i,round(run[0]['err'],3),run[0]['orient'],'|',R['tag'],round(R['err'],3),round(F['err'],3),'|',good,' '.join(s))
print('wrong,right',score)
