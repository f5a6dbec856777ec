"""Studies of many solves: multi-start, design-study sweeps, where they run, the reproduction runs.

- :mod:`~tetheropt.studies.sweep`       sweep specs, case expansion, resumable runs, summary tables
- :mod:`~tetheropt.studies.executors`   local process pool or Dask cluster
- :mod:`~tetheropt.studies.multistart`  multi-start as a sweep over starting points
- :mod:`~tetheropt.studies.reproduce`   the note's two cases (runs; the report is in :mod:`tetheropt.report`)
"""
