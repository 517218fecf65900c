"""Family ``zdt1``: Zitzler–Deb–Thiele ZDT1 (2 objectives, analytic front f2 = 1 − √f1)."""
from __future__ import annotations

import math
import time
from typing import Any, Mapping

from .base import Family, register_family


def _zdt1(inputs: Mapping[str, float], params: Mapping[str, Any]) -> dict[str, float]:
    """ZDT1 on x1..xn ∈ [0, 1]: f1 = x1, g = 1 + 9·mean(x2..xn), f2 = g(1 − √(f1/g)).

    Test-only params: ``delay_s`` (sleep per evaluation), ``busy_s`` (CPU time burnt per
    evaluation), ``fail_x1_between`` [a, b]
    (raise for a ≤ x1 ≤ b, to exercise failure handling), ``noise_free``, ``f2_bias``
    (f2 + bias·(1 − x1): a cheap "low-fidelity" twin for the multi-fidelity tests).
    """
    delay = float(params.get("delay_s", 0.0))
    if delay > 0:
        time.sleep(delay)
    busy = float(params.get("busy_s", 0.0))
    if busy > 0:                       # CPU-bound stand-in for an expensive model (benchmarks)
        t_end = time.process_time() + busy
        while time.process_time() < t_end:
            pass
    xs = [float(inputs[k]) for k in sorted(inputs, key=lambda s: int(s[1:]))]
    fb = params.get("fail_x1_between")
    if fb is not None and fb[0] <= xs[0] <= fb[1]:
        raise RuntimeError(f"injected failure: x1 = {xs[0]:.6g} in {list(fb)}")
    f1 = xs[0]
    g = 1.0 + 9.0 * (sum(xs[1:]) / (len(xs) - 1)) if len(xs) > 1 else 1.0
    f2 = g * (1.0 - math.sqrt(f1 / g)) + float(params.get("f2_bias", 0.0)) * (1.0 - f1)
    return {"f1": f1, "f2": f2}


register_family(Family("zdt1", _zdt1, ("f1", "f2"), None, {},
                       description="ZDT1 benchmark (analytic Pareto front f2 = 1 - sqrt(f1))"))
