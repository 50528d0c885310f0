"""The one way the plots make a figure: a bare ``matplotlib.figure.Figure``, outside
pyplot, so that importing or calling them chooses no backend (a notebook's inline
figures keep working) and keeps no global figure state to close. ``Figure.savefig``
renders PNG/SVG/PDF through matplotlib's own canvases; a notebook shows a returned
Figure as the value of a cell."""

from __future__ import annotations

from matplotlib.figure import Figure

__all__ = ["subplots"]


def subplots(nrows: int = 1, ncols: int = 1, *, figsize=None, **kw):
    """(Figure, axes) like ``pyplot.subplots(nrows, ncols, figsize=..., **kw)`` (sharex,
    squeeze, gridspec_kw ...), the Figure not registered with pyplot."""
    fig = Figure(figsize=figsize)
    return fig, fig.subplots(nrows, ncols, **kw)
