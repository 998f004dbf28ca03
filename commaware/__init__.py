"""commaware — communication-aware robotics (Y. Yan, 2016), as a library.

Subpackages and modules (conventions: CONTRIBUTING.md in the repository root):

- :mod:`commaware.channel` — RSSI ingestion, Lemma 1 fit, Lemma 2 prediction, simulator (ch. 2.1, 3.1),
  and :class:`commaware.channel.ChannelMap`, the predicted map every planner reads (CNR in 1/W)
- :mod:`commaware.comm` — BER and communication power models (ch. 2.2)
- :mod:`commaware.motion` — motion energy models (ch. 2.3)
- planners, one package per chapter, each with a ``plan_*`` function that plans on a map:
  :mod:`commaware.router` (ch. 3, ``plan_relay``), :mod:`commaware.fixed_path` (ch. 4, ``plan_drive``),
  :mod:`commaware.site_visit` (ch. 5, ``plan_visit``), :mod:`commaware.clustering` (ch. 6, ``plan_collect``)
- :mod:`commaware.plans` — the workflow edge from the channel stage's artifacts to those planners
- :mod:`commaware.claims` — the registry of the dissertation's checkable claims
- :mod:`commaware.report` — the HTML reproduction report builder
"""

__version__ = "0.1.0"
