"""Sweeps: many runs of one base with values changed, on Dask (docs/sweeps.md).

spec (the sweep file and its runs) · runner (one run and its row) · table (the results
CSV, appended as runs finish, resumable) · engine (Dask or a plain loop).
"""
