"""The UR5 from plan to compensation in Python: design, judge, measure (virtually),
identify, compare with the truth through its estimable part, compensate, and one
figure of the residuals before and after calibration.

    pip install ./crates/armcal-py matplotlib
    python examples/spatial_notebook.py [FIGURE.png]

CI runs it and checks it with `mypy --strict`.
"""

import pathlib
import sys
import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import armcal  # noqa: E402

HERE = pathlib.Path(__file__).resolve().parent
figure = pathlib.Path(sys.argv[1]) if len(sys.argv) > 1 else pathlib.Path("ur5-residuals.png")
start = time.perf_counter()

ur5 = armcal.Arm.from_toml(HERE / "ur5.toml")
print(f"{ur5.kind} arm, {ur5.n} joints {ur5.joint_names[0]}…, {len(ur5.parameter_names)} parameters, unit {ur5.unit}")

# 1. A D-optimal plan of 30 poses over the joint box, and its quality.
plan = armcal.plan(ur5, 30)
ev = armcal.evaluate(ur5, plan["poses"])
print(f"plan: D-efficiency {ev['d_efficiency']:.3f}, condition number {ev['condition_number']:.1f}, rank {ev['rank']} of {ev['p']}")

# 2. Virtual measurements of the true arm (examples/ur5-errors.toml) at σ = 0.05 mm.
truth = str(HERE / "ur5-errors.toml")
data = armcal.synth(ur5, plan["poses"], truth, seed=7)

# 3. Identification; the estimate against the truth's estimable part.
r = armcal.identify(ur5, data)
target = armcal.estimable(ur5, truth)
worst = max(abs(p["estimate"] - target[p["name"]]) / (p["std"] or 1.0) for p in r["parameters"])
sigma_hat = r["sigma_hat"]
print(
    f"identify: {len(r['parameters'])} identified, {len(r['fixed'])} held; σ̂ = "
    f"{sigma_hat if sigma_hat is None else round(sigma_hat, 4)}; worst |estimate − estimable truth| = {worst:.2f} std errors"
)

# 4. The information matrix and the predicted covariance of the estimates agree.
info = armcal.information(ur5, plan["poses"])
print(f"information: {info.shape[0]}×{info.shape[1]}, symmetric to {np.abs(info - info.T).max():.1e}")

# 5. Compensation: readings that put the marker on two targets.
c = armcal.compensate(ur5, r, [[400.0, 100.0, 300.0], [300.0, -200.0, 500.0]])
print("compensate: q =", np.round(c["q"], 3).tolist())

# 6. The residual of every pose before and after calibration.
q = data[:, : ur5.n]
measured = data[:, ur5.n :]
before = np.linalg.norm(measured - ur5.fk(q), axis=1)
after = np.linalg.norm(measured - ur5.fk(q, r), axis=1)
fig, ax = plt.subplots(figsize=(6, 3.5))
ax.semilogy(before, "o-", label="nominal")
ax.semilogy(after, "s-", label="calibrated")
ax.set_xlabel("pose")
ax.set_ylabel("marker residual (mm)")
ax.legend()
fig.tight_layout()
fig.savefig(figure, dpi=100)
print(f"figure: {figure} (RMS {np.sqrt((before**2).mean()):.3f} → {np.sqrt((after**2).mean()):.4f} mm)")
print(f"run time: {time.perf_counter() - start:.2f} s")
