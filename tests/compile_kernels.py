"""Compile (or load) every compiled kernel once, before the test workers start (``make test``):
the workers then share the cache instead of each compiling the same kernels at once."""

from __future__ import annotations

import time

import handsynth as hs
from handsynth import manipulate as mp
from handsynth.engines.fast_engine import warm_up


def main() -> None:
    t0 = time.perf_counter()
    warm_up(notice=False)
    grid = hs.get_grid("coarse")
    res = hs.workspace(hs.SYMMETRIC_HAND, hs.SYMMETRIC_PARAMS, grid=grid)
    res.stability(kp=100.0)
    padded = hs.Hand.from_design(hs.SYMMETRIC_HAND).with_pads(0.05)  # the rolling kernels
    hs.workspace(padded, hs.SYMMETRIC_PARAMS, grid=grid).stability(kp=100.0)
    mp.follow(hs.SYMMETRIC_HAND, mp.start_grasp(hs.SYMMETRIC_HAND, grid=grid), "t1=0.01@2")
    mp.follow(padded, mp.start_grasp(padded, grid=grid), "t1=0.01@2")  # a rolling path's checks (M9a)
    from handsynth.hands.objects import Ellipsoid

    shaped = hs.Hand.from_design(hs.SYMMETRIC_HAND).with_object(Ellipsoid((0.25, 0.25, 0.2))).with_pads(0.05)
    mp.follow(shaped, mp.start_grasp(shaped, grid=grid), "t1=0.01@2")  # the shapes' compiled twin (R1-R4)
    print(f"kernels ready in {time.perf_counter() - t0:.1f} s (compiled once, or loaded from the cache)")


if __name__ == "__main__":
    main()
