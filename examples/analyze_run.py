"""Look at a run as one would in a notebook: load its log, see who controlled it, tabulate, plot.

    python examples/analyze_run.py runs/retrieval-<UTC>/retrieval.mcap
"""

import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from tether_sim.analysis import RunData, compute_metrics  # noqa: E402

data = RunData.from_log(sys.argv[1])
print(f"model {data.model}, controlled by {', '.join(data.controllers) or 'nobody'}, "
      f"{data.step.size} states, inputs {list(data.input_names)}")
df = data.to_dataframe()  # one row per step, columns with units (needs pandas)
print(df[["time_s", "r_m", "tension_tether_N", "cmd_tension_N"]].describe())
print({k: v for k, v in compute_metrics(data).items() if k.startswith(("min_", "max_", "final_"))})
ax = df.plot(x="time_s", y="r_m", legend=False)
ax.set_xlabel("time (s)")
ax.set_ylabel("separation r (m)")
plt.savefig(sys.argv[1] + ".r.png", dpi=100)
print(f"figure: {sys.argv[1]}.r.png")
