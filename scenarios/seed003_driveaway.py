#!/usr/bin/env python3
"""Write scenarios/seed003_driveaway.csv: the bus platform acceleration of seed 003 §3.

"A linearly increasing acceleration profile (jerk: 0.3 g/s) was applied until the platform reached
a velocity of 30 km/h": a(t) = j t with j = 0.3 g = 2.942 m/s³ until v = j t²/2 = 8.333 m/s, i.e.
for t_r = sqrt(2 v / j) = 2.380 s, peak 7.00 m/s²; then 0 (the bus cruises). Sampled at 1000 Hz
(the scenario interpolates linearly, exact on the ramp; the drop at t_r takes one 1 ms sample),
followed by 1.0 s of zeros (the seed's return phase). Deterministic: `python3
scenarios/seed003_driveaway.py` rewrites the same file.
"""
import math
import os

RATE_HZ = 1000.0
G = 9.80665
JERK = 0.3 * G
SPEED = 30.0 / 3.6
T_RAMP = math.sqrt(2.0 * SPEED / JERK)
T_AFTER = 1.0


def main():
    n = int(math.floor((T_RAMP + T_AFTER) * RATE_HZ)) + 1
    path = os.path.join(os.path.dirname(os.path.abspath(__file__)), "seed003_driveaway.csv")
    with open(path, "w") as f:
        f.write("time_s,accel_m_s2\n")
        for i in range(n):
            t = i / RATE_HZ
            a = JERK * t if t <= T_RAMP else 0.0
            f.write(f"{t:.3f},{a:.6f}\n")


if __name__ == "__main__":
    main()
