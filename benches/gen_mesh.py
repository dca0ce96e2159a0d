#!/usr/bin/env python3
"""Writes a benchmark mesh as OBJ to stdout.

    gen_mesh.py torus-knot SEGMENTS SIDES   # a (3, 2) torus knot tube: 2 * SEGMENTS * SIDES triangles
    gen_mesh.py uv-sphere RINGS SLICES      # a latitude-longitude sphere: 2 * RINGS * SLICES triangles,
                                            # less the degenerate ones at the poles

torus-knot 1024 128 is the 262,144-triangle knot and uv-sphere 566 564 the 637,320-triangle sphere
of docs/performance.md. The knot has long thin triangles wound through one another, the sphere's
slivers crowd at the poles: both are harder on a BVH than the bumpy sphere's even triangles.
"""
import math
import sys


def torus_knot(segments, sides, p=3, q=2, big=1.0, small=0.4, tube=0.12):
    def centre(t):
        r = big + small * math.cos(q * t)
        return (r * math.cos(p * t), r * math.sin(p * t), small * math.sin(q * t))

    vertices = []
    for i in range(segments):
        t = 2 * math.pi * i / segments
        c = centre(t)
        # A frame from the curve's tangent (central difference) and a fixed axis.
        h = 1e-4
        a, b = centre(t - h), centre(t + h)
        tan = [b[k] - a[k] for k in range(3)]
        tl = math.sqrt(sum(x * x for x in tan))
        tan = [x / tl for x in tan]
        up = (0.0, 0.0, 1.0)
        n = [up[1] * tan[2] - up[2] * tan[1], up[2] * tan[0] - up[0] * tan[2], up[0] * tan[1] - up[1] * tan[0]]
        nl = math.sqrt(sum(x * x for x in n))
        n = [x / nl for x in n]
        bn = [tan[1] * n[2] - tan[2] * n[1], tan[2] * n[0] - tan[0] * n[2], tan[0] * n[1] - tan[1] * n[0]]
        for j in range(sides):
            s = 2 * math.pi * j / sides
            cs, sn = math.cos(s), math.sin(s)
            vertices.append([c[k] + tube * (cs * n[k] + sn * bn[k]) for k in range(3)])
    faces = []
    for i in range(segments):
        for j in range(sides):
            a = i * sides + j
            b = i * sides + (j + 1) % sides
            c = ((i + 1) % segments) * sides + j
            d = ((i + 1) % segments) * sides + (j + 1) % sides
            faces.append((a, c, d))
            faces.append((a, d, b))
    return vertices, faces


def uv_sphere(rings, slices):
    vertices = []
    for i in range(rings + 1):
        theta = math.pi * i / rings
        for j in range(slices):
            phi = 2 * math.pi * j / slices
            vertices.append([math.sin(theta) * math.cos(phi), math.cos(theta), math.sin(theta) * math.sin(phi)])
    faces = []
    for i in range(rings):
        for j in range(slices):
            a = i * slices + j
            b = i * slices + (j + 1) % slices
            c = a + slices
            d = b + slices
            if i > 0:
                faces.append((a, b, d))
            if i < rings - 1:
                faces.append((a, d, c))
    return vertices, faces


def main():
    kinds = {"torus-knot": torus_knot, "uv-sphere": uv_sphere}
    if len(sys.argv) != 4 or sys.argv[1] not in kinds:
        sys.exit(__doc__)
    vertices, faces = kinds[sys.argv[1]](int(sys.argv[2]), int(sys.argv[3]))
    out = sys.stdout
    out.write(f"# {sys.argv[1]} {sys.argv[2]} {sys.argv[3]}: {len(faces)} triangles\n")
    out.writelines(f"v {x:.7f} {y:.7f} {z:.7f}\n" for x, y, z in vertices)
    out.writelines(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in faces)


if __name__ == "__main__":
    main()
