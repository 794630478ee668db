"""Spectra, peak tables, steady-state summaries and studies of trajectories and logs."""
