#!/usr/bin/env python3
"""MuJoCo steps/s on an MJCF model exported by biodyn, for the side-by-side in docs/benchmarks.md.

The model is biodyn's own export (`biodyn model export huston17 --format mjcf`): pure rigid-body
dynamics, contacts disabled, no damping or armature. MuJoCo is set to the integrator and step that
biodyn's criterion benchmark `huston17/rk4_1ms_rigid_1000_steps` uses (RK4, 1 ms), and times blocks of
1000 `mj_step` calls (1 s of simulated time) from the same kind of state: joints bent by up to 0.3 rad,
velocities up to 1.5 rad/s. Median over repeats, one thread.

usage: mujoco_step.py MODEL.xml [--repeats 41] [--steps 1000]
"""
import argparse
import statistics
import time

import mujoco
import numpy as np


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("mjcf")
    ap.add_argument("--repeats", type=int, default=41)
    ap.add_argument("--steps", type=int, default=1000)
    args = ap.parse_args()
    m = mujoco.MjModel.from_xml_path(args.mjcf)
    m.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
    m.opt.timestep = 1e-3
    d = mujoco.MjData(m)
    nv = m.nv
    dq = 0.3 * np.sin(0.37 * np.arange(nv))
    v0 = 1.5 * np.cos(0.71 * np.arange(nv))
    q0 = m.qpos0.copy()
    mujoco.mj_integratePos(m, q0, dq, 1.0)
    times = []
    for _ in range(args.repeats):
        d.qpos[:] = q0
        d.qvel[:] = v0
        d.time = 0.0
        t = time.perf_counter()
        for _ in range(args.steps):
            mujoco.mj_step(m, d)
        times.append(time.perf_counter() - t)
    med = statistics.median(times)
    print(f"mujoco {mujoco.__version__}: nq={m.nq} nv={nv}, RK4 1 ms: "
          f"{med * 1e3:.2f} ms per {args.steps} steps (median of {args.repeats}; "
          f"min {min(times) * 1e3:.2f}, max {max(times) * 1e3:.2f}) = {args.steps / med:.0f} steps/s")


if __name__ == "__main__":
    main()
