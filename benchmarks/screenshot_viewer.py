"""Screenshot of the seeding viewer (cloud, seeds, mesh) for the README: docs/viewer.png.

Drives the viewer through the same callbacks the clicks use, runs the closed
reconstruction of sample_data/torus.ply from its PickPoints seeds (four
inside the tube, one outside in the hole) and saves a screenshot with the
widgets; the mesh is drawn half transparent so the seeds inside show. Headless::

    PYTHONPATH=. python3 benchmarks/screenshot_viewer.py                 # EGL (Mesa llvmpipe)
    PYTHONPATH=. xvfb-run -a -s "-screen 0 1280x960x24" \\
        python3 benchmarks/screenshot_viewer.py --backend openGL3_glfw  # or an X server
"""

import argparse
import os
import struct
import zlib

import numpy as np

from lexfilter.viewer import SeedingSession, SeedingViewer, _load_points

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def write_png_palette(path, rgb, colors=256):
    """Write an (h, w, 3) uint8 image as an 8-bit palette PNG: the most frequent
    colours (at 5 bits per channel), every pixel mapped to the nearest one;
    a small file for the README with numpy, scipy and zlib only. The last 64 entries
    go to frequent colours far from the others, so small seeds keep their colour."""
    from scipy.spatial import cKDTree

    px = rgb[..., :3].reshape(-1, 3).astype(np.int64)
    code = (px >> 3) @ np.array([1024, 32, 1])
    uniq, inv, cnt = np.unique(code, return_inverse=True, return_counts=True)
    uniq5 = np.stack([uniq // 1024, (uniq // 32) % 32, uniq % 32], axis=1)
    by_count = np.argsort(cnt)[::-1]
    first = by_count[:colors - 64]
    # then the most frequent colours far from those (small seeds of a distinct hue)
    far, _ = cKDTree(uniq5[first]).query(uniq5[by_count])
    extra = by_count[far > 4][:colors - first.size]
    pal5 = uniq5[np.r_[first, extra]]
    _, nearest = cKDTree(pal5).query(uniq5)
    idx = nearest[inv].astype(np.uint8).reshape(rgb.shape[:2])
    palette = np.zeros((colors, 3), dtype=np.uint8)
    palette[:len(pal5)] = (pal5 * 255 + 15) // 31
    h, w = idx.shape
    raw = np.concatenate([np.zeros((h, 1), np.uint8), idx], axis=1).tobytes()

    def chunk(tag, data):
        return struct.pack(">I", len(data)) + tag + data + struct.pack(
            ">I", zlib.crc32(tag + data) & 0xFFFFFFFF)

    with open(path, "wb") as fh:
        fh.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 3, 0, 0, 0))
                 + chunk(b"PLTE", palette.tobytes()) + chunk(b"IDAT", zlib.compress(raw, 9))
                 + chunk(b"IEND", b""))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--input", default=os.path.join(ROOT, "sample_data", "torus.ply"))
    ap.add_argument("--pp", default=os.path.join(ROOT, "sample_data", "torus_picked_points.pp"))
    ap.add_argument("--out", default=os.path.join(ROOT, "docs", "viewer.png"))
    ap.add_argument("--backend", default="openGL3_egl")
    ap.add_argument("--size", default="1100x800")
    args = ap.parse_args(argv)

    import polyscope as ps

    session = SeedingSession(_load_points(args.input), path=os.path.relpath(args.input))
    session.load_pp(args.pp)
    viewer = SeedingViewer(session, point_radius=0.0025)
    w, h = map(int, args.size.split("x"))
    ps.set_program_name("lexfilter view")
    ps.set_window_size(w, h)
    ps.init(args.backend)
    ps.set_frame_tick_limit_fps_mode("ignore_limits")
    viewer.register()
    ps.look_at((2.2, -2.6, 2.4), (0.0, 0.0, -0.2))
    viewer.on_run("closed")
    viewer.wait()
    for _ in range(3):
        ps.frame_tick()
    ps.set_transparency_mode("pretty")
    mesh = ps.get_surface_mesh(viewer.MESH)
    mesh.set_transparency(0.55)
    ps.frame_tick()
    os.makedirs(os.path.dirname(args.out), exist_ok=True)
    buf = ps.screenshot_to_buffer(transparent_bg=False, include_UI=True)
    write_png_palette(args.out, np.asarray(buf))
    print(f"{session.status}\nsaved {args.out}")


if __name__ == "__main__":
    main()
