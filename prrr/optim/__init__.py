"""Optimisers of the redundant rail positions along a trajectory."""
