#!/usr/bin/env python3
"""ssme.compute_ssme from arrays against the C++ engine on the paper-scale sequence.

The sequence is perf/bench_ssme.cc's: a 1334 x 2048 image, a 7300-vertex GT head and a
5000-vertex prediction on another triangulation, 150 frames, N_H = 30, five regions. Here its
frames are numpy arrays (float32, (150, V, 3)) built by the same formulas; bench_ssme builds them
on demand in C++. Each sample is one fresh process: `bench_ssme --threads T` (its printed wall
time of ComputeSsme) or this script's child (the wall time of the compute_ssme call), so both
include the same one-time costs (Embree's device, TBB's and OpenMP's threads). The two are
interleaved, alternating which goes first, because the machine's speed drifts; the medians of
the wall and CPU times and the Python time's excess over the C++ time are printed (the target:
at most 3%).

usage: bench_compute_ssme.py [--repeat N] [--threads T] [--bench-ssme PATH]
"""

import argparse
import json
import math
import os
import pathlib
import re
import resource
import statistics
import subprocess
import sys
import time

import numpy as np

WIDTH, HEIGHT = 1334, 2048
FRAMES, WINDOWS = 150, 30


class HeadModel:
    """perf/bench_ssme.cc's HeadModel: a displaced ellipsoidal cap with a mouth, moving rigidly."""

    def __init__(self, nu, nw, bump, yaw_amp, lag):
        self.yaw_amp, self.lag = yaw_amp, lag
        umax, wmax = math.radians(80), math.radians(75)
        j, i = np.meshgrid(np.arange(nw), np.arange(nu), indexing="ij")
        self.u = (-umax + 2 * umax * i / (nu - 1)).ravel()
        self.w = (-wmax + 2 * wmax * j / (nw - 1)).ravel()
        a = (np.arange(nw - 1)[:, None] * nu + np.arange(nu - 1)[None, :]).ravel()
        b, c = a + 1, a + nu
        d = c + 1
        self.triangles = np.stack([np.stack([a, b, d], 1), np.stack([a, d, c], 1)], 1).reshape(
            -1, 3).astype(np.uint32)
        r = 1 + bump * np.sin(5 * self.u) * np.cos(4 * self.w)
        self.rest = np.stack([110 * r * np.cos(self.w) * np.sin(self.u), -165 * r * np.sin(self.w),
                              -100 * r * np.cos(self.w) * np.cos(self.u)], axis=1)
        self.mouth = np.exp(-(self.u**2) / 0.15 - (self.w + 0.45) ** 2 / 0.03)

    def frame(self, t):
        phase = t - self.lag
        mouth_amp = 6 * math.sin(2 * math.pi * phase / 30)
        yaw = self.yaw_amp * math.sin(2 * math.pi * phase / 90)
        pitch = 0.08 * math.sin(2 * math.pi * phase / 70)
        rot_y = np.array([[math.cos(yaw), 0, math.sin(yaw)], [0, 1, 0],
                          [-math.sin(yaw), 0, math.cos(yaw)]])
        rot_x = np.array([[1, 0, 0], [0, math.cos(pitch), -math.sin(pitch)],
                          [0, math.sin(pitch), math.cos(pitch)]])
        offset = np.array([8 * math.sin(2 * math.pi * t / 120), 5 * math.sin(2 * math.pi * t / 80),
                           1000 + 15 * math.sin(2 * math.pi * t / 100)])
        x = self.rest.copy()
        x[:, 1] += mouth_amp * self.mouth
        return (x @ (rot_y @ rot_x).T + offset).astype(np.float32)

    def frames(self, count):
        return np.stack([self.frame(t) for t in range(count)])

    def regions(self):
        """bench_ssme's five regions of the GT vertices."""
        u, w = np.abs(self.u), self.w
        return {
            "face": np.arange(len(u)),
            "eyes": np.flatnonzero((u > 0.2) & (u < 0.6) & (w > 0.2) & (w < 0.45)),
            "nose": np.flatnonzero((u < 0.2) & (w > -0.2) & (w < 0.3)),
            "mouth": np.flatnonzero((u < 0.5) & (w > -0.6) & (w < -0.3)),
            "ears": np.flatnonzero(u > 1.2),
        }


def child(threads):
    """One timed compute_ssme call; prints its wall time and face figures as JSON."""
    import ssme

    gt_model = HeadModel(73, 100, 0.03, 0.20, 0.0)
    pred_model = HeadModel(50, 100, 0.025, 0.19, 0.3)
    gt, pred = gt_model.frames(FRAMES), pred_model.frames(FRAMES)
    camera = ssme.PinholeCamera(K=[[5000, 0, 666.5], [0, 5000, 1023.5], [0, 0, 1]],
                                image_size=(WIDTH, HEIGHT))
    regions = gt_model.regions()
    cpu_start, start = cpu_seconds(), time.perf_counter()
    result = ssme.compute_ssme(gt, gt_model.triangles, camera, pred, pred_model.triangles, camera,
                               gt_regions=regions, windows=WINDOWS, threads=threads)
    wall, cpu = time.perf_counter() - start, cpu_seconds() - cpu_start
    face = result["regions"]["face"]
    print(json.dumps({"wall": wall, "cpu": cpu, "rays": result["rays_cast"], "ssme": face["ssme"],
                      "coverage": face["coverage"]}))


def cpu_seconds():
    """User + system CPU seconds of the process so far, as bench_ssme measures them."""
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


def find_bench_ssme():
    import ssme

    candidate = pathlib.Path(ssme.__file__).resolve().parents[2] / "bin" / "bench_ssme"
    return candidate if candidate.is_file() else None


def run_cpp(bench_ssme, threads):
    out = subprocess.run([str(bench_ssme), "--threads", str(threads)], check=True,
                         capture_output=True, text=True).stdout
    wall = float(re.search(rf"^threads {threads}: wall ([0-9.]+) s, ([0-9.]+) M rays", out,
                           re.M).group(1))
    cpu = float(re.search(r"^\s+cpu ([0-9.]+) s", out, re.M).group(1))
    face = re.search(r"^\s+face\s+ssme (\S+) coverage (\S+)", out, re.M)
    return {"wall": wall, "cpu": cpu, "ssme": float(face.group(1)),
            "coverage": float(face.group(2))}


def run_python(threads):
    out = subprocess.run([sys.executable, __file__, "--child", "--threads", str(threads)],
                         check=True, capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeat", type=int, default=5, help="samples of each (default 5)")
    parser.add_argument("--threads", type=int, default=2, help="threads (default 2)")
    parser.add_argument("--bench-ssme", help="the bench_ssme program (default: beside the "
                        "build tree of the imported ssme)")
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        child(args.threads)
        return 0
    bench_ssme = pathlib.Path(args.bench_ssme) if args.bench_ssme else find_bench_ssme()
    if bench_ssme is None or not bench_ssme.is_file():
        print("bench_compute_ssme: bench_ssme not found; pass --bench-ssme PATH", file=sys.stderr)
        return 2
    print(f"paper-scale sequence: {WIDTH}x{HEIGHT}, {FRAMES} frames, N_H = {WINDOWS}, "
          f"{args.threads} threads; {args.repeat} samples each, interleaved")
    cpp, python = [], []
    for rep in range(args.repeat):
        order = [("C++", run_cpp, cpp), ("Python", run_python, python)]
        if rep % 2:
            order.reverse()
        for name, run, samples in order:
            if name == "C++":
                sample = run(bench_ssme, args.threads)
            else:
                sample = run(args.threads)
            samples.append(sample)
            print(f"  sample {rep + 1} {name:6s}: wall {sample['wall']:.3f} s, cpu "
                  f"{sample['cpu']:.3f} s, face SSME-bar {sample['ssme']:.6f} px, coverage "
                  f"{sample['coverage']:.4f}", flush=True)
    for key, what in (("wall", "wall"), ("cpu", "CPU (user + system, all threads)")):
        cpp_median = statistics.median(s[key] for s in cpp)
        python_median = statistics.median(s[key] for s in python)
        difference = 100 * (python_median / cpp_median - 1)
        verdict = "within" if difference <= 3 else "more than"
        print(f"median {what}: C++ bench_ssme {cpp_median:.3f} s, Python compute_ssme "
              f"{python_median:.3f} s: Python {difference:+.1f}% ({verdict} 3% over C++)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
