"""Feasibility checker times on a 90 s demonstration: checks (1)–(2), and with check (3).

Run: ``python benchmarks/bench_feasibility.py``. The demonstration is the 90 s valve approach
of :mod:`uvms_opt.feasibility.samples` (10 Hz, 901 samples), checked in calm water and under
the 75 % jet (above the 70 % calibration: check (3) then solves a trajectory the robot cannot
follow exactly). Check (3) is solved by the Gauss–Newton SQP (the default) and, as the peer in
the same run, by IPOPT on the same NLP (exact Hessian); the ratio is printed. The first check (3)
compiles the stage functions into the user cache (a few seconds, once per machine; excluded by
a warm-up on a short trajectory).
"""

import os
import time

import numpy as np

from robot_model import UvmsModel
from uvms_opt.feasibility import check_feasibility
from uvms_opt.feasibility.samples import valve_approach


def timed(demo, current, uvms, repeats=1, **kwargs):
    """Median wall time [s] of ``check_feasibility`` and the last report."""
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        report = check_feasibility(demo, current, uvms=uvms, **kwargs)
        times.append(time.perf_counter() - t0)
    return float(np.median(times)), report


def main():
    print(f"load average (1, 5, 15 min) at start: {os.getloadavg()}, cores: {os.cpu_count()}")
    uvms = UvmsModel()
    demo = valve_approach(uvms)
    timed(valve_approach(uvms, duration_s=5.0), 0.0, uvms, optimise=True)  # warm-up, compile
    fast, _ = timed(demo, 0.0, uvms, repeats=5)
    print(f"checks (1)-(2), {demo.t_s.size} samples: median {fast:.2f} s (target <= 2 s)")
    for current in (0.0, 75.0):
        sqp, report = timed(demo, current, uvms, optimise=True)
        dev = report.max_deviation_m
        print(
            f"checks (1)-(3), {current:.0f} % jet, SQP: {sqp:.1f} s (target <= 15 s); "
            f"{dev['solver']}; max deviation tool {dev['ee']:.4f} m, vehicle {dev['vehicle']:.4f} m"
        )
        peer, report = timed(demo, current, uvms, optimise=True, solver="ipopt")
        dev = report.max_deviation_m
        print(
            f"checks (1)-(3), {current:.0f} % jet, IPOPT: {peer:.1f} s; {dev['solver']}; "
            f"max deviation tool {dev['ee']:.4f} m, vehicle {dev['vehicle']:.4f} m"
        )
        print(f"ratio (IPOPT / SQP, whole check): {peer / sqp:.1f}x")
    print(f"load average at end: {os.getloadavg()}")


if __name__ == "__main__":
    main()
