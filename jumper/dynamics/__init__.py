"""Dynamics: determinate problem, muscle paths, static optimization, joint reactions."""
