"""Whole jobs over the stages, as the API and the commands run them: an analysis of a
motion (load sharing with its files, figures and pages), the parameter study, synthetic EMG,
the runner of many cases in worker processes or on Dask. May import every earlier stage up to
``view``."""
