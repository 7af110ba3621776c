"""Docking paths for the wheelchair: obstacle grid, exact footprint checks, Reeds-Shepp planning with
OMPL, Ruckig timing and replanning. A pure library: numpy and frozen dataclasses in and out; it sees
the world only through a validity object (`planning.validity.StateValidity`).

Entry points: `occupancy.OccupancyGrid`, `validity.StateValidity`, `planner.plan_docking`,
`timing.time_path`, `replan.replan`, `config.load_planner_config`.
"""
