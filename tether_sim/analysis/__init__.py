"""From a run (in memory or an MCAP log) to metrics and figures."""

from tether_sim.analysis.run_data import RunData
from tether_sim.analysis.metrics import compute_metrics, check_expectations

__all__ = ["RunData", "compute_metrics", "check_expectations"]
