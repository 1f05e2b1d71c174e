"""Monte Carlo campaigns: dispersions and failures, Dask execution, storage, statistics."""

from .report import campaign_report, statistics
from .runner import CampaignOutcome, execute_case, finished_runs, run_campaign, store_case
from .spec import Campaign, Case, draw_case, load_campaign

__all__ = [
    "Campaign",
    "CampaignOutcome",
    "Case",
    "campaign_report",
    "draw_case",
    "execute_case",
    "finished_runs",
    "load_campaign",
    "run_campaign",
    "statistics",
    "store_case",
]
