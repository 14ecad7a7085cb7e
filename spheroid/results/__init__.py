"""What a run returns: the run object, its profiles and views, its archive format, the
resorption clock of a finite horizon and the grid-dependence flags; the provenance every
output carries (version and model) and the short console and notebook views of results."""
