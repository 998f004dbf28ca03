"""Plans on measured maps: the workflow edge from the channel stage's artifacts to the planners.

- :mod:`.config` — the ``plans`` section of the config: validation of each plan against the
  campaigns the channel stage knows (at DAG-build time), the inputs a plan needs;
- :mod:`.pipeline` — one function per workflow step: run one plan (``plan.json``, a CSV a
  robot could execute, a figure on the predicted map) and write the report section;
- :mod:`.realise` — a plan re-evaluated with other channel values at the positions it uses (the
  true field of a simulated campaign, the held-out readings of a measured one);
- :mod:`.validate` — a plan on a measured campaign re-made without each spatially blocked fold of
  its readings and checked against that fold's readings, pooled over the folds
  (``validated_on_measurements``); :mod:`.validate_compare` — one fold's comparison and the pooling;
  :mod:`.validate_report` — that check's report table row and route figure.
- :mod:`.online` — ``online: true``: a drive or visit plan also executed on the channel revealed along
  its way, re-planned as the map is conditioned on what the robot measured, and in hindsight.

Dependencies point one way: this package uses the chapter packages' ``plan`` modules
(:func:`commaware.router.plan_relay`, :func:`commaware.fixed_path.plan_drive`,
:func:`commaware.site_visit.plan_visit`, :func:`commaware.clustering.plan_collect`); no
chapter imports it.
"""

from .config import CHAPTER_OF_TASK, TASKS, active_plans, plan_campaigns

__all__ = ["CHAPTER_OF_TASK", "TASKS", "active_plans", "plan_campaigns"]
