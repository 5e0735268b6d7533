"""Regenerate the MeshLab round-trip fixtures of tests/test_meshlab_roundtrip.py.

Writes the two input clouds (ASCII PLY, float32-exact coordinates so that
MeshLab's float output reproduces them bit for bit), then runs Debian's
MeshLab 2020.09 ``meshlabserver`` under ``xvfb-run`` with the selection
scripts next to this file and keeps what it saved::

    python3 tests/data/roundtrip/make_fixtures.py

``*_meshlab.ply`` are written by real meshlabserver with ``-m vf`` (vertex
flags: a ``property int flags`` whose bit 0x20 is the selection); the
``.pp`` files are written by hand from the PickPoints format.
"""

import os
import subprocess
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))


def sphere(n=360, band=0.12):
    """Fibonacci sphere without the points within `band` of the equator."""
    i = np.arange(n) + 0.5
    z = 1 - 2 * i / n
    phi = np.pi * (1 + 5 ** 0.5) * i
    r = np.sqrt(1 - z * z)
    p = np.c_[r * np.cos(phi), r * np.sin(phi), z]
    return p[np.abs(p[:, 2]) > band]


def ring(k=16):
    a = 2 * np.pi * np.arange(k) / k
    return np.c_[np.cos(a), np.sin(a), np.zeros(k)]


def write_ascii_ply(path, points):
    pts = np.asarray(points, dtype=np.float32)
    with open(path, "w") as fh:
        fh.write(f"ply\nformat ascii 1.0\nelement vertex {len(pts)}\nproperty float x\n"
                 f"property float y\nproperty float z\nend_header\n")
        for x, y, z in pts.tolist():
            fh.write(f"{x:.9g} {y:.9g} {z:.9g}\n")


def inputs():
    s = sphere()
    # closed: the sphere and two seed markers near the centre (to be selected)
    write_ascii_ply(os.path.join(HERE, "sphere_markers.ply"),
                    np.r_[s, [[0.0, 0.0, 0.0], [0.125, 0.0, 0.0]]])
    # open: the sphere and its equator drawn as 16 points (to be selected)
    write_ascii_ply(os.path.join(HERE, "sphere_ring.ply"), np.r_[s, ring()])


def meshlabserver(src, script, dst):
    cmd = ["xvfb-run", "-a", "meshlabserver", "-i", src, "-o", dst, "-m", "vf", "-s", script]
    subprocess.run(cmd, check=True, capture_output=True, timeout=120)


if __name__ == "__main__":
    inputs()
    if "--inputs-only" in sys.argv:
        sys.exit(0)
    for name, script in (("sphere_markers", "select_markers.mlx"),
                         ("sphere_ring", "select_equator.mlx")):
        meshlabserver(os.path.join(HERE, f"{name}.ply"), os.path.join(HERE, script),
                      os.path.join(HERE, f"{name}_meshlab.ply"))
