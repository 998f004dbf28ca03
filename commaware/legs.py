"""Columns every execution table of a moving robot's plan shares (``plan.csv`` of a drive or a visit plan).

A row is a leg in execution order: a move from (x0, y0) to (x1, y1), or a stop where the robot stands;
consecutive legs join. Each planner adds the columns of its own task around these
(:data:`commaware.fixed_path.plan.DRIVE_COLUMNS`, :data:`commaware.site_visit.plan.VISIT_COLUMNS`).
"""

__all__ = ["LEG_GEOMETRY_COLUMNS"]

#: Where and when a leg runs: name -> meaning (unit), in table order.
LEG_GEOMETRY_COLUMNS = {
    "x0_m": "x where the leg starts, m",
    "y0_m": "y where the leg starts, m",
    "x1_m": "x where the leg ends, m (a stop: x0_m)",
    "y1_m": "y where the leg ends, m (a stop: y0_m)",
    "length_m": "distance driven, m (0 for a stop)",
    "t_start_s": "time the leg begins, s after the start",
}
