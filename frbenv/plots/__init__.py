"""Figures (matplotlib is imported inside the functions): Campbell, log dec and maps here,
run-up waterfalls and reports in `frbenv.plots.runup`."""
from frbenv.plots.linear import campbell, family_maps, logdec_map, logdec_vs_speed

__all__ = ["campbell", "family_maps", "logdec_map", "logdec_vs_speed"]
