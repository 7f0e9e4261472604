"""From a measured drive to a model: the identification experiment and the grey-box fit (docs/identification.md).

* :mod:`gearplay.identify.log` -- reading and validating a drive's log (CSV / parquet);
* :mod:`gearplay.identify.experiment` -- ``gearplay experiment``: the keeper, slow reversals, a multisine;
* :mod:`gearplay.identify.signals`, :mod:`gearplay.identify.initial` -- the model-free analysis and the
  initial estimates;
* :mod:`gearplay.identify.predict`, :mod:`gearplay.identify.problem`, :mod:`gearplay.identify.fit` -- the
  windowed replay through the compiled engine and the least-squares fit;
* :mod:`gearplay.identify.intervals` -- standard errors, intervals, the window bootstrap;
* :mod:`gearplay.identify.report`, :mod:`gearplay.identify.figures` -- what ``gearplay identify`` writes.

Import-light: the submodules are imported where they are used.
"""
