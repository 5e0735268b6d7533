"""The benchmark cloud: a noisy unit-sphere shell, seeded (one definition for every script)."""

import numpy as np


def noisy_sphere(n, seed=0, sigma=0.002):
    """`n` points on the unit sphere with Gaussian radial noise `sigma` (fraction of the radius)."""
    rng = np.random.default_rng(seed)
    p = rng.standard_normal((n, 3))
    p /= np.linalg.norm(p, axis=1, keepdims=True)
    p *= 1.0 + sigma * rng.standard_normal((n, 1))
    return p
