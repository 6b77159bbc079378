#!/usr/bin/env python3
"""Write scenarios/seed004_random.csv: the seat acceleration of seed004_random_jolt.toml.

A stand-in for the NIOSH mining-equipment record of seed 004 Fig. 8.4 (not available): a
random-phase multisine per axis, flat from 1 to 20 Hz (lines every 0.1 Hz, phases from a seeded
generator), scaled to an RMS of 40 in/s² vertical (≈ 1.0 m/s²) and 20 in/s² fore-aft and lateral
(≈ 0.5 m/s²), 5 s at 200 Hz, in in/s² like the seed's figures. Faded in and out over 0.25 s so the
record starts and ends at rest. Deterministic: `python3 scenarios/seed004_random.py` rewrites the
same file.
"""
import math
import os
import random

RATE_HZ = 200.0
DURATION_S = 5.0
RMS_IN_S2 = {"ax_in_s2": 20.0, "ay_in_s2": 20.0, "az_in_s2": 40.0}
FADE_S = 0.25


def multisine(rng, n):
    freqs = [1.0 + 0.1 * k for k in range(191)]  # 1.0 .. 20.0 Hz
    phases = [rng.uniform(0.0, 2.0 * math.pi) for _ in freqs]
    out = []
    for i in range(n):
        t = i / RATE_HZ
        out.append(sum(math.sin(2.0 * math.pi * f * t + p) for f, p in zip(freqs, phases)))
    rms = math.sqrt(sum(x * x for x in out) / n)
    return [x / rms for x in out]


def main():
    rng = random.Random(4)
    n = int(round(DURATION_S * RATE_HZ)) + 1
    cols = {}
    for name, rms in RMS_IN_S2.items():
        x = multisine(rng, n)
        for i in range(n):
            t = i / RATE_HZ
            w = min(1.0, t / FADE_S, (DURATION_S - t) / FADE_S)
            x[i] *= rms * 0.5 * (1.0 - math.cos(math.pi * max(w, 0.0)))
        cols[name] = x
    path = os.path.join(os.path.dirname(os.path.abspath(__file__)), "seed004_random.csv")
    with open(path, "w") as f:
        f.write("time_s," + ",".join(cols) + "\n")
        for i in range(n):
            f.write(f"{i / RATE_HZ:.3f}," + ",".join(f"{cols[c][i]:.4f}" for c in cols) + "\n")


if __name__ == "__main__":
    main()
