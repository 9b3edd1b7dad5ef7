"""Redraw the "RMS against speed" figure of the shipped review of the spur
reducer (reports/spur-reducer-review_rms_vs_speed.svg) with matplotlib.

    pip install ./python matplotlib
    python python/examples/rms_vs_speed.py [design.toml] [out.png]

The review plots the RMS of the weighted states of its band objective
(here the mesh velocities q1' and q2', units b_n w_n) against the input
speed at the best mounting, the worst and as drawn (phi_2 = 0), on the
run-up and the run-down branch, with the resonance conditions in the band.
The script takes the mountings, the speed grid and the objective's weights
from the check, sweeps the three phasings with continuation both ways, and
draws the same curves.
"""

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import gearopt  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
design_file = Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "designs" / "spur-reducer.toml"
out = Path(sys.argv[2]) if len(sys.argv) > 2 else Path("rms_vs_speed.png")

d = gearopt.Design.load(design_file)
r = d.check()
print(r.decision)
picks = [("best", r.optimal_phi2), ("worst", r.worst_phi2), ("phi_2 = 0", 0.0)]
s = d.sweep(
    speed_rpm=r.objective.speed_rpm,
    phi2=[phi for _, phi in picks],
    direction="both",
)
columns = ["q1", "q2", "q3", "dq1", "dq2", "dq3"]
names = ["q1", "q2", "q3", "q1'", "q2'", "q3'"]
weighted = [k for k, w in enumerate(r.objective.definition.weights) if w > 0]
c = s.columns
fig, axes = plt.subplots(len(weighted), 1, figsize=(9, 3.5 * len(weighted)), squeeze=False)
for ax, k in zip(axes[:, 0], weighted):
    for i, (label, phi) in enumerate(picks):
        for branch in ("up", "down"):
            rows = [j for j in range(len(c.phi2)) if c.phi2[j] == phi and c.direction[j] == branch]
            ax.plot(
                c.speed_rpm[rows],
                c["rms_" + columns[k]][rows],
                "-" if i == 0 else "--",
                label=f"{label} (phi_2 = {phi:.3f}), run-{branch}",
            )
    for res in r.resonances:
        if res.in_band:
            ax.axvline(res.speed_rpm, color="grey", lw=0.6, ls=":")
    unit = "units of the half backlash b_n" if k < 3 else "units of b_n w_n"
    ax.set_title(f"RMS {names[k]} against speed ({unit})")
    ax.set_xlabel("input speed (rpm)")
    ax.set_ylabel(f"RMS {names[k]}")
    ax.legend(fontsize=7)
fig.suptitle(f"{d.name}: grey dotted lines are the resonance conditions in the band", fontsize=9)
fig.tight_layout()
fig.savefig(out, dpi=110)
print(f"wrote {out}")
