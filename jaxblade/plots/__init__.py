"""Plots (matplotlib): one function per figure, each returning a bare Figure (no backend
chosen, no pyplot state: :mod:`jaxblade.plots.canvas`). Never imported by the core."""
