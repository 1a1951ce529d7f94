"""Campaigns (`tethersim sweep`): parameter sweeps, Monte Carlo and gain tuning over in-process
runs.

A campaign file (docs/campaigns.md) names a base scenario, the values to vary (dotted paths
into the scenario mapping), the metrics to collect and where to write the results table. The
cases run on a local process pool or a Dask cluster with the same results either way.
"""

from tether_sim.campaign.spec import CampaignSpec, load_campaign, parse_campaign

__all__ = ["CampaignSpec", "load_campaign", "parse_campaign"]
