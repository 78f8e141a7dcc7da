"""Candidate maps of `candidate-dump.patch` against the truth (SCAPE shares
its numbering, so the true map is the identity): Euclidean mean error over
sqrt(area), and the heat kernel energies at four times, over the whole
source and within 0.1 / 0.2 / 0.3 sqrt(area) (Euclidean) of its HKS
maxima. python3 analyse.py DUMP_DIR OUT.json, from the project root."""
import numpy as np, os, sys, glob
M=os.environ.get('SCAPE_MESHES','../shared/scb/Data/SCAPE/Meshes')
def read_off(f):
    t=open(f).read().split()
    nv,nf=int(t[1]),int(t[2]); i=4
    v=np.array(t[i:i+3*nv],float).reshape(nv,3); i+=3*nv
    F=np.array(t[i:i+4*nf],int).reshape(nf,4)[:,1:]
    return v,F
def area(v,F):
    return 0.5*np.linalg.norm(np.cross(v[F[:,1]]-v[F[:,0]],v[F[:,2]]-v[F[:,0]]),axis=1).sum()
cache={}
def mesh(name):
    if name not in cache:
        v,F=read_off(f'{M}/{name}.off'); cache[name]=(v,F,np.sqrt(area(v,F)))
    return cache[name]
RADII=[0.1,0.2,0.3]
def runs_of(rows):
    """A pair's candidate rows split into runs (each starts at 'initial')."""
    runs=[]
    for r in rows:
        if r['tag']=='initial': runs.append([])
        runs[-1].append(r)
    return runs
def analyse(d):
    s,t=os.path.basename(d).split('-')
    vs,_,as_=mesh(s); vt,_,at=mesh(t)
    h1=[np.loadtxt(f'{d}/h1-{k}.txt') for k in range(4)]
    h2=[np.loadtxt(f'{d}/h2-{k}.txt') for k in range(4)]
    m1=np.loadtxt(f'{d}/mass1.txt')
    ext=np.loadtxt(f'{d}/source_extremities.txt',int,ndmin=1)
    dist=np.min(np.linalg.norm(vs[:,None,:]-vs[ext][None,:,:],axis=2),axis=1)/as_
    masks={r:dist<r for r in RADII}
    # standardise each signature by the source's spread, so times compare
    sd=[np.sqrt(np.sum(m1*(h-np.sum(m1*h)/m1.sum())**2)/m1.sum()) for h in h1]
    rows=[]
    for line in open(f'{d}/index.tsv'):
        name,tag,o,e,dd=line.split('\t')
        m=np.loadtxt(f'{d}/{name}',int)
        err=np.linalg.norm(vt[m]-vt,axis=1)/at
        row=dict(name=name,tag=tag,orient=float(o),energy=float(e),distortion=float(dd),err=float(np.mean(err)))
        for k in range(4):
            diff=(h1[k]-h2[k][m])/sd[k]
            row[f'E{k}']=float(np.sqrt(np.sum(m1*diff**2)/m1.sum()))
            for r in RADII:
                w=m1*masks[r]
                row[f'E{k}r{r}']=float(np.sqrt(np.sum(w*diff**2)/w.sum()))
        rows.append(row)
    return s,t,rows
if __name__=='__main__':
    import json
    out={}
    for d in sorted(glob.glob(sys.argv[1]+'/*-*')):
        if not os.path.exists(f'{d}/done'): continue
        s,t,rows=analyse(d)
        out[f'{s}-{t}']=rows
    json.dump(out,open(sys.argv[2],'w'))
    print(len(out),'pairs')
