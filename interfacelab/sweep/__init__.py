"""Sweeps: grids of runs on Dask (dask.distributed), resumable, with a manifest.

:mod:`.spec` reads and validates the TOML specification, :mod:`.runner` plans the runs,
submits one task per run and records the results, :mod:`.aggregate` averages replicates
and feeds ``fit cwt`` / ``fit sharpening``.
"""
