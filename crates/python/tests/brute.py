"""Brute-force references in numpy, float64: the distance from points to every triangle and the
winding number. Used by the tests and by benches/report.py as independent answers."""

import numpy as np


def point_triangle_distance(p, a, b, c):
    """Distances from points p (n, 3) to every triangle (a, b, c each (m, 3)): (n, m), float64.
    Ericson's region tests, vectorised."""
    p = p[:, None, :]
    ab, ac, ap = b - a, c - a, p - a
    d1, d2 = np.sum(ab * ap, -1), np.sum(ac * ap, -1)
    bp = p - b
    d3, d4 = np.sum(ab * bp, -1), np.sum(ac * bp, -1)
    cp = p - c
    d5, d6 = np.sum(ab * cp, -1), np.sum(ac * cp, -1)
    va, vb, vc = d3 * d6 - d5 * d4, d5 * d2 - d1 * d6, d1 * d4 - d3 * d2
    denom = np.where(va + vb + vc == 0, 1, va + vb + vc)
    v, w = vb / denom, vc / denom
    q = a + ab * v[..., None] + ac * w[..., None]
    # Edge and vertex regions, in Ericson's order of precedence (later ones override).
    def seg(x, y):
        t = np.clip(np.sum((p - x) * (y - x), -1) / np.maximum(np.sum((y - x) ** 2, -1), 1e-300), 0, 1)
        return x + (y - x) * t[..., None]

    on_bc = (va <= 0) & (d4 - d3 >= 0) & (d5 - d6 >= 0)
    on_ac = (vb <= 0) & (d2 >= 0) & (d6 <= 0)
    on_ab = (vc <= 0) & (d1 >= 0) & (d3 <= 0)
    q = np.where(on_bc[..., None], seg(b, c), q)
    q = np.where(on_ac[..., None], seg(a, c), q)
    q = np.where(on_ab[..., None], seg(a, b), q)
    q = np.where(((d6 >= 0) & (d5 <= d6))[..., None], c, q)
    q = np.where(((d3 >= 0) & (d4 <= d3))[..., None], b, q)
    q = np.where(((d1 <= 0) & (d2 <= 0))[..., None], a, q)
    return np.linalg.norm(p - q, axis=-1)


def winding_number(p, a, b, c):
    """Σ solid angles / 4π (van Oosterom–Strackee) of every triangle seen from each point."""
    x, y, z = a[None] - p[:, None], b[None] - p[:, None], c[None] - p[:, None]
    lx, ly, lz = (np.linalg.norm(v, axis=-1) for v in (x, y, z))
    det = np.sum(x * np.cross(y, z), -1)
    den = lx * ly * lz + np.sum(x * y, -1) * lz + np.sum(y * z, -1) * lx + np.sum(z * x, -1) * ly
    return np.sum(2 * np.arctan2(det, den), -1) / (4 * np.pi)
