"""Finite element side: hardware description, structures, engines, modes and residual flexibility."""
