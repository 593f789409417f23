"""Steady fluid-structure solver that regenerates the look-up tables

Installed as ``dclab_hyperlut.solver`` (extra ``solver``). Its content
comes with the solver issues.
"""
