"""Identification of model parameters from measurements (``edtest fit-battery``)."""
