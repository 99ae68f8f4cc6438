"""Names the dead-code check (``tests/test_dead_code.py``, vulture) must not report: used
from outside the library's own source, so no call to them appears in it. Each line is an
attribute access vulture counts as a use; this file is parsed, never run.
"""
# ruff: noqa
# fmt: off

# OMPL calls these overrides of its C++ virtuals (planner/search/ompl_adapter.py)
_.isValid; _.checkMotion; _.stateCost; _.motionCost; _.motionCostHeuristic; _.isSymmetric

# Dask calls the worker preload's hook with the worker (skidsteer/sweeps/_dask_worker.py)
_.dask_setup; _.worker

# signatures a protocol fixes: a signal handler's (signum, frame); os.walk's triple
_.signum; _.frame; _.dirs

# a status value users and JSON read (PlanStatus.NO_ROUTE, "no feasible route")
_.NO_ROUTE

# public helpers and fields of result records, read by users, tests and benchmarks
_.maps_dir            # planner.maps: the embedded maps' folder
_.arc_scalar          # FastModel: one operating point in plain floats (benchmarks/bench_model.py)
_.max_rel_error; _.max_abs_error    # FastModel: its measured accuracy against the exact model
_.lo_limit            # feasibility.SpeedInterval: what bounds the interval from below
_.initial_residuals   # fitting.FitResult
_.sat_voltage_l; _.sat_voltage_r    # simulate.Controller: the drive's voltage limit per side
_.end_x; _.end_y; _.kappa_cmd; _.worst_pct   # planner.arcs records
_.free_radii          # LocalPlanner: the radii a free search may use
_.accepted; _.seconds  # plan: the cost trace's points
_.e_terrain; _.n_g; _.main_solve_time_s      # planner.profile_problem, profile_nlp, profile_result: the NLP's records
_.trajectory          # check_files: the trajectory checked
_.shape_full          # worldmap.RasterWindow: the raster's whole size

# plan_refine.RefineStats: the vertex polish's counters, written to JSON stats["refine"] by to_dict
_.polish_accepted; _.polish_removed
# planner.profile_nlp.n_z: the interval model's size, a record field read when debugging
_.n_z

# CasADi calls these overrides of casadi.Callback (planner/profiles/profile_nlp.py's assembled NLP)
_.get_n_in; _.get_n_out; _.get_name_in; _.get_name_out; _.get_sparsity_in; _.eval
