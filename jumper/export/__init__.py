"""Exporters of a jumper model to peer tools (biorbd, OpenSim), for cross-validation (extra ``peers``)."""
