"""Experiment grids (many training runs, one folder each, a shared Optuna queue) and their report."""
