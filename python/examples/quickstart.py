"""Quickstart (the README's Python example): nominal sweep and case-2
interval bounds of the HP response, plotted with matplotlib.

    pip install ./python matplotlib
    python python/examples/quickstart.py      # writes quickstart.png
"""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.collections import LineCollection

import dualrub

rotor = dualrub.Rotor.reference()
s = dualrub.sweep(rotor, 0.0, 1500.0)          # continuation, Nh = 5
u = dualrub.uq(rotor, case=2)                  # e1 ± 10 %, Chebyshev q = 4
b = u.bounds["r_h"]                            # columns of bounds.csv
print(s.rub_bands[0]["omega_enter"], s.folds[0]["omega1"])

fig, ax = plt.subplots(figsize=(7, 4), dpi=120)
# The band: a segment from the lower to the upper bound at every polar
# angle sample (as the CLI's uq_r_h plot draws it).
seg = np.stack([np.c_[b["omega_lo"], b["r_lo"] * 1e3], np.c_[b["omega_hi"], b["r_hi"] * 1e3]], axis=1)
ax.add_collection(LineCollection(seg, colors="tab:red", lw=2, alpha=0.5, label="bounds, case 2 (e1 ± 10 %)"))
ax.plot(s.omega1, s.r_h * 1e3, color="tab:blue", lw=1, label="nominal r_h")
ax.axhline(rotor.params()["delta"] * 1e3, color="k", ls="--", lw=0.8, label="clearance δ")
for f in s.folds:
    ax.plot(f["omega1"], f["r_h"] * 1e3, "ko", ms=4)
ax.set_xlabel("ω1 [rad/s]")
ax.set_ylabel("r_h [mm]")
ax.set_xlim(700, 1250)
ax.legend(loc="upper left", fontsize=8)
fig.tight_layout()
fig.savefig("quickstart.png")
