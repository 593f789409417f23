"""Campaigns: sampling, the run store, the runner (processes or Dask); importable without NGSolve"""
