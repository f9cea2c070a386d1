"""Render benchmark: frames/s of draw only and draw + encode. Prints figures.

    .venv/bin/python benchmarks/bench_render.py [--frames 150] [--sample DIR]
        [--scenario FILE.yaml]   # wall time of sim.pipeline.runner.run with and without video
        [--no-scenario]

The wall-time run defaults to ``benchmarks/formation_10.yaml``, a 20 s, 10-agent
scenario, at 1280x720 and at 640x480 (``--no-scenario`` skips it).

A synthetic moving formation: n boxes on a grid, translating and slowly rotating, each
sensing two neighbours (so ~2n arrows), maintained links on the sensing pairs, a few
obstacles, some agents with the avoidance term active and a contact now and then.
"""

from __future__ import annotations

# First, as in a run: numpy's and numba's CPU target (controllers/determinism.py).
import controllers  # noqa: F401

# isort: split
import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from sim.video.colours import agent_colours
from sim.video.renderer import Renderer
from sim.video.scene import Frame, Scene
from sim.video.writer import VideoWriter


def synthetic(n: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    cols = int(np.ceil(np.sqrt(n)))
    k = np.arange(n)
    beta = 2.0 * ((k % cols) + 1j * (k // cols))
    beta -= beta.mean()
    sensing = sorted({(int(i), int(j)) for i in range(n) for j in ((i + 1) % n, (i + cols) % n)
                      if i != j})
    sensing = np.array(sensing, np.int64).reshape(-1, 2)
    links = np.array(sorted({(min(i, j), max(i, j)) for i, j in sensing}), np.int64)
    ext = float(np.abs(beta).max()) + 2
    obst_c = np.array([ext + 6 + 1j * ext * 0.5, ext + 14 - 1j * ext * 0.4])
    scene = Scene(
        name=f"synthetic-{n}", lengths=rng.uniform(0.8, 1.2, n), widths=rng.uniform(0.4, 0.6, n),
        colours=agent_colours(n), obstacles_c=obst_c, obstacles_phi=np.array([0.3, -0.5]),
        obstacles_l=np.array([3.0, 2.0]), obstacles_w=np.array([1.0, 1.5]),
        sensing=sensing, links=links, r_a=0.1, R_a=0.6, r_m=4.5, R_m=6.0,
        bounds=(-ext - 1, -ext - 1, ext + 20, ext + 1), camera="fit")

    def frame(t: float) -> Frame:
        rot = np.exp(1j * 0.05 * t)
        p = beta * rot * (1 + 0.05 * np.sin(t)) + 0.8 * t + 0.1 * np.sin(3 * t + k)
        phi = 0.05 * t + 0.3 * np.sin(0.7 * t + k)
        d = np.abs(p[links[:, 0]] - p[links[:, 1]]) - 1.0 if links.size else np.zeros(0)
        act = (np.sin(2 * t + k) > 0.6)
        contacts = p[:1] + 0.5 if int(t * 30) % 20 == 0 else np.zeros(0, complex)
        hud = {"formation error": f"{0.01 * np.exp(-t / 5):.4f}", "min clearance": "0.41 m",
               "contacts": "0", "links lost": f"{int((d >= 6).sum())}"}
        return Frame(t=t, p=p, phi=phi, link_d=d, avoid_active=act, contacts=contacts, hud=hud)

    return scene, frame


def bench(n, size, frames, encode, threaded=True, sample=None):
    scene, make = synthetic(n)
    fr = [make(k / 30) for k in range(frames)]
    r = Renderer(scene, size)
    for f in fr[:3]:  # warm-up (fonts, caches)
        r.draw(f)
    r = Renderer(scene, size)
    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        if encode:
            with VideoWriter(Path(d) / "b.mp4", 30, size, threaded=threaded,
                             channels="bgr") as vw:  # as sim.pipeline.runner feeds it
                for f in fr:
                    vw.append(r.draw(f, order="bgr"))
            mb = (Path(d) / "b.mp4").stat().st_size / 1e6
        else:
            for f in fr:
                img = r.draw(f)
            mb = None
        el = time.perf_counter() - t0
    if sample is not None and not encode:
        import imageio.v2 as imageio
        imageio.imwrite(Path(sample) / f"sample_{n}_{size[0]}x{size[1]}.png", img)
    return frames / el, mb


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--frames", type=int, default=150)
    ap.add_argument("--sample", type=Path, default=None, help="write a PNG of the last frame")
    ap.add_argument("--scenario", type=Path, default=Path(__file__).with_name("formation_10.yaml"),
                    help="time sim.pipeline.runner.run on this scenario with and without video")
    ap.add_argument("--no-scenario", action="store_true", help="skip the wall-time run")
    a = ap.parse_args()
    print(f"{'size':>9} {'agents':>6} {'draw fps':>9} {'draw+encode fps':>16} "
          f"{'(serial encode)':>16} {'MB per 10 s':>11}")
    for size in [(1280, 720), (640, 480)]:
        for n in (10, 100):
            d, _ = bench(n, size, a.frames, False, sample=a.sample)
            e, mb = bench(n, size, a.frames, True)
            s, _ = bench(n, size, a.frames, True, threaded=False)
            print(f"{size[0]:>4}x{size[1]:<4} {n:>6} {d:>9.1f} {e:>16.1f} {s:>16.1f} "
                  f"{mb * 300 / a.frames:>11.2f}", flush=True)
    if not a.no_scenario:
        run_wall(a.scenario)


def run_wall(path: Path, sizes=((1280, 720), (640, 480))):
    """Wall and CPU time of one run without and with video (a target of at most 1x), at
    each video size (the scenario's ``video.fps``; each size its own pair of runs)."""
    import resource

    from sim.pipeline.runner import run
    from sim.scenario import load

    def cpu():
        s = resource.getrusage(resource.RUSAGE_SELF)
        c = resource.getrusage(resource.RUSAGE_CHILDREN)
        return s.ru_utime + s.ru_stime, c.ru_utime + c.ru_stime

    base = load(path)
    print(f"\n{path}: {base.timing.duration:g} s, video at {base.video.fps} fps")
    for size in sizes:
        sc = base.with_video(source="bench_render", size=size)
        with tempfile.TemporaryDirectory() as d:
            c0, t0 = cpu(), time.perf_counter()
            run(sc)
            c1, t1 = cpu(), time.perf_counter()
            run(sc, video=Path(d) / "v.mp4")
            c2, t2 = cpu(), time.perf_counter()
            mb = (Path(d) / "v.mp4").stat().st_size / 1e6
        print(f"  {size[0]}x{size[1]}: without video {t1 - t0:5.1f} s "
              f"(python CPU {c1[0] - c0[0]:.1f} s); with video {t2 - t1:5.1f} s "
              f"(python CPU {c2[0] - c1[0]:.1f} s, ffmpeg CPU {c2[1] - c1[1]:.1f} s, "
              f"{mb:.2f} MB) -> video adds {(t2 - t1) / (t1 - t0) - 1:.2f}x", flush=True)


if __name__ == "__main__":
    main()
