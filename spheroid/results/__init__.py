"""What a run returns: the run object, its profiles and views, its archive format, the
resorption clock of a finite horizon and the grid-dependence flags."""
