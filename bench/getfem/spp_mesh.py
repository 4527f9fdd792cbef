"""Conforming quadratic hexahedral mesh of one SPP body for GetFEM.

One body is a cylindrical pillar (radius R, length L) on a substrate block
(W x W x T), pillar and block one conforming mesh, as in SPEC.md section 1.
The cross-section is an O-grid:

* a central square of half-width R/2 (ns x ns elements),
* an inner ring from that square to the circle (ns per side, nr1 radial),
* a substrate ring from the circle to a square of half-width a (nr2 radial),
* substrate bands from that square to the block edge (nb radial, graded).

The circle therefore has 4 ns elements around. Elements are 27-node
GT_QK(3,2) hexahedra whose nodes lie exactly on the circle, so the pillar
surface is curved (no facets). The block is graded in depth from `h_top`
at the pillar root; the pillar has nzc uniform layers.

Every element is built with its local (xi, eta, zeta) frame right-handed
(positive Jacobian): GetFEM requires it, and a mirrored body therefore is
generated directly rather than by reflecting a mesh.
"""
import numpy as np
import getfem as gf


def _patches(R, a, B, ns, nr1, nr2, nb, grade):
    """In-plane patches: (map(xi, eta) -> (x, y), n_xi, eta_nodes, in_pillar).

    eta_nodes are the patch's radial subdivision points in [0, 1]."""
    c0 = 0.5 * R
    lin = lambda n: np.linspace(0.0, 1.0, n + 1)
    # geometric radial grading of the outer bands: widths grow by `grade`
    w = grade ** np.arange(nb)
    band = np.concatenate([[0.0], np.cumsum(w) / w.sum()])
    P = [(lambda u, v: (c0 * (2 * u - 1), c0 * (2 * v - 1)), ns, lin(ns), True)]
    for k in range(4):
        c, s_ = np.cos(k * np.pi / 2), np.sin(k * np.pi / 2)

        def rot(x, y, c=c, s_=s_):
            return c * x - s_ * y, s_ * x + c * y

        # s = 1 - 2u runs the side clockwise, which keeps det(J) > 0 with v outward
        def inner(u, v, rot=rot):  # square c0 -> circle R
            s = 1 - 2 * u
            th = s * np.pi / 4
            return rot((1 - v) * c0 + v * R * np.cos(th), (1 - v) * c0 * s + v * R * np.sin(th))

        def ring(u, v, rot=rot):  # circle R -> square a
            s = 1 - 2 * u
            th = s * np.pi / 4
            return rot((1 - v) * R * np.cos(th) + v * a, (1 - v) * R * np.sin(th) + v * a * s)

        def bands(u, v, rot=rot):  # square a -> block edge B
            s = 1 - 2 * u
            r = (1 - v) * a + v * B
            return rot(r, r * s)

        P += [(inner, ns, lin(nr1), True), (ring, ns, lin(nr2), False), (bands, ns, band, False)]
    return P


def depth_layers(thickness, h_top, n):
    """n layer interfaces from 0 to `thickness`, the first layer h_top thick,
    the others growing geometrically (ratio found by bisection)."""
    if n == 1:
        return np.array([0.0, thickness])
    lo, hi = 1.0, 10.0
    for _ in range(200):
        r = 0.5 * (lo + hi)
        total = h_top * (r ** n - 1) / (r - 1)
        lo, hi = (r, hi) if total < thickness else (lo, r)
    h = h_top * r ** np.arange(n)
    return np.concatenate([[0.0], np.cumsum(h) * thickness / h.sum()])


def spp_body(R=1.5, L=4.8, W=15.0, T=9.0, ns=4, nr1=2, nr2=1, a=3.0, nb=1, grade=2.0,
             nzc=8, nzb=4, h_top=0.6, x0=0.0, y0=0.0, z0=0.0, up=True):
    """One body; pillar axis at (x0, y0).

    up=True : block z in [z0 - T, z0], pillar z in [z0, z0 + L] (bottom body).
    up=False: block z in [z0, z0 + T], pillar z in [z0 - L, z0] (top body)."""
    m = gf.Mesh('empty', 3)
    gt = gf.GeoTrans('GT_QK(3,2)')
    q = np.array([0.0, 0.5, 1.0])
    d = depth_layers(T, h_top, nzb)
    if up:
        zb, zc = z0 - d[::-1], np.linspace(z0, z0 + L, nzc + 1)
    else:
        zb, zc = z0 + d, np.linspace(z0 - L, z0, nzc + 1)
    for f, nx, eta, in_pillar in _patches(R, a, 0.5 * W, ns, nr1, nr2, nb, grade):
        for zs in ([zb, zc] if in_pillar else [zb]):
            for i in range(nx):
                for j in range(len(eta) - 1):
                    for k in range(len(zs) - 1):
                        pts = []
                        for kk in q:  # tensor-product node order, x fastest
                            for jj in q:
                                for ii in q:
                                    x, y = f((i + ii) / nx, eta[j] + jj * (eta[j + 1] - eta[j]))
                                    pts.append((x + x0, y + y0, zs[k] + kk * (zs[k + 1] - zs[k])))
                        m.add_convex(gt, np.array(pts).T)
    m.optimize_structure()
    return m


def set_regions(m, R, L, x0, y0, z0, up, driven, contact, tips=True, eps=1e-6):
    """`driven`: the outer block face (bottom of the bottom body, top of the
    top body); `contact`: the pillar's lateral surface and, if tips, its tip face."""
    zc0, zc1 = (z0, z0 + L) if up else (z0 - L, z0)
    f = m.outer_faces_in_box([x0 - R - eps, y0 - R - eps, zc0 - eps],
                             [x0 + R + eps, y0 + R + eps, zc1 + eps])
    if not tips:
        f = f[:, np.abs(m.normal_of_faces(f)[2]) < 0.5]
    m.set_region(contact, f)
    m.set_region(driven, m.outer_faces_with_direction([0, 0, -1 if up else 1], 0.01))
