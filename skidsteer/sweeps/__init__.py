"""Sweeps of tasks (plan, profile, check, fit, compare) on Dask distributed: the spec, its tasks, one runner per task kind, the cluster, the run with its records, and the report."""
