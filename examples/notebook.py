"""The paper's Table III from Python: the accuracy of the identified errors for n = 2, 3, 4
links and m = 3, 20 poses of the Fourier plan, by Monte Carlo (2 000 trials, with each of
the two estimators, exact and iterative) against the prediction σ²(ΣJᵀJ)⁻¹ (16).

    pip install ./crates/armcal-py
    python examples/notebook.py

Every cell of a notebook can be one block of this file. CI runs it and checks it with
`mypy --strict`.
"""

from typing import Optional

import numpy as np
import numpy.typing as npt

import armcal

LENGTHS = [260.0, 180.0, 120.0, 100.0]           # mm (the paper's arm)
ERRORS = {"dl": [1.5, -0.6, -0.4, 0.7], "dq": [0.5, -0.5, 0.7, -0.3]}   # mm, degrees


def fmt(v: Optional[npt.NDArray[np.float64]]) -> str:
    return "n/a" if v is None else "[" + " ".join(f"{x:.4f}" for x in v) + "]"


print(f"{'n':>2} {'m':>3} {'estimator':>9}  {'σ(Δl) sim':>24}  {'σ(Δl) pred':>24}  {'σ(Δθ)° sim':>26}")
for n in (2, 3, 4):
    arm = armcal.Arm(lengths=LENGTHS[:n], sigma=0.1)
    errors = {k: v[:n] for k, v in ERRORS.items()}
    for m in (3, 20):
        try:
            p = armcal.plan(arm, m=m, method="fourier", certificate=False)
        except (armcal.UnusableResultError, armcal.InputError) as why:
            print(f"{n:>2} {m:>3}  not identifiable: {why}")
            continue
        for method in ("exact", "iterative"):
            s = armcal.simulate(arm, p["poses"], errors=errors, trials=2_000, seed=2011, method=method)
            print(
                f"{n:>2} {m:>3} {method:>9}  {fmt(s['dl_std']):>24}  "
                f"{fmt(s['predicted']['dl_std']):>24}  {fmt(s['dtheta_std']):>26}"
            )
