"""The campaign's public names, where the README and ``docs/outputs.md`` import them from.

:func:`run_campaign` (:mod:`doe.campaign.run`) runs a study's campaign in its
folder; :func:`prepare_design` (:mod:`doe.campaign.plan`) validates a study
and makes its design without writing anything; :class:`RunSummary`
(:mod:`doe.summary`) is what a run returns.
"""

from doe.campaign.plan import Plan, prepare_design
from doe.campaign.run import run_campaign
from doe.summary import RunSummary

__all__ = ["Plan", "RunSummary", "prepare_design", "run_campaign"]
