# Usage: python3 benches/gen_bumpy_sphere.py LEVEL [COPIES] > mesh.obj
# A level-LEVEL icosphere (20 * 4^LEVEL triangles) with a deterministic bumpy radius; COPIES
# (default 1) spheres side by side along x, 2.5 radii apart. Level 8 is the 1,310,720-triangle
# mesh of the Embree comparison; `9 2` is the 10,485,760-triangle mesh of the scale run
# (docs/performance.md).
import math, sys
t = (1 + 5 ** 0.5) / 2
v = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t), (0, -1, -t), (0, 1, -t), (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
def nrm(p):
    l = math.sqrt(p[0]**2 + p[1]**2 + p[2]**2); return (p[0]/l, p[1]/l, p[2]/l)
v = [nrm(p) for p in v]
f = [(0,11,5),(0,5,1),(0,1,7),(0,7,10),(0,10,11),(1,5,9),(5,11,4),(11,10,2),(10,7,6),(7,1,8),(3,9,4),(3,4,2),(3,2,6),(3,6,8),(3,8,9),(4,9,5),(2,4,11),(6,2,10),(8,6,7),(9,8,1)]
level = int(sys.argv[1])
copies = int(sys.argv[2]) if len(sys.argv) > 2 else 1
for _ in range(level):
    mid = {}
    def m(a, b):
        k = (a, b) if a < b else (b, a)
        if k not in mid:
            pa, pb = v[a], v[b]
            v.append(nrm((pa[0]+pb[0], pa[1]+pb[1], pa[2]+pb[2]))); mid[k] = len(v) - 1
        return mid[k]
    nf = []
    for a, b, c in f:
        ab, bc, ca = m(a, b), m(b, c), m(c, a)
        nf += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
    f = nf
out = sys.stdout
w = out.write
for k in range(copies):
    dx = 2.5 * (k - (copies - 1) / 2)
    for x, y, z in v:
        r = 1 + 0.05 * math.sin(13 * x) * math.sin(11 * y) * math.sin(7 * z)
        w(f"v {x*r+dx:.6f} {y*r:.6f} {z*r:.6f}\n")
for k in range(copies):
    o = k * len(v) + 1
    for a, b, c in f:
        w(f"f {a+o} {b+o} {c+o}\n")
