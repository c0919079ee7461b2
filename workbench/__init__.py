"""DEM cross-validation workbench: one scenario, several engines, checked against theory."""

__version__ = "0.1.0"
