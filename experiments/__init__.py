"""Experiment runner (Hydra) and reproduction scripts for pijax."""
