"""One module per figure of the paper; ``compute(quality)`` returns data, ``plot(data, path)`` draws it.

* :mod:`paper_figs.fig1` ... :mod:`paper_figs.fig9` -- the figures, each docstring says what it
  draws; docs/figures.md what matches the paper's caption and what does not;
* :mod:`paper_figs.table1` -- Table 1, computed from the Fig. 6 and Fig. 8 data;
* :mod:`paper_figs.build` -- builds them all (``sizecontrol figures``);
* :mod:`paper_figs._common` -- shared drawing helpers.

Importing this package is free (it imports nothing).
"""

#: figure qualities: ``draft`` (coarse grids, quick) and ``paper`` (finer grids and tolerances)
QUALITIES = ("draft", "paper")
#: the accuracy preset (:mod:`spheroid.integrate.presets`) whose grid a full-spheroid figure uses at each
#: quality; a figure that departs from it (Fig. 7's draft sweep, coarser than any preset, is a
#: sketch of the phase diagram) says so where it sets its grid
QUALITY_PRESETS = {"draft": "default", "paper": "accurate"}
