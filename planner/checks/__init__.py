"""Checks of a plan, a profile, a route file or a timed trajectory against each motor's limits with the exact model, and the calibration's coverage and energy interval of a route (assessment)."""
