"""Recordings: base points, CSV markers, filtering and differentiation."""
