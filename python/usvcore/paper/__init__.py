"""The paper's studies and their reports, apart from the library.

- :mod:`usvcore.paper.reproduce` (``usvcore reproduce``): Tables 2 and 3 and Figs. 3-8 of the
  paper, with the sensitivity and error-source runs; its report in
  :mod:`usvcore.paper.reproduce_report`;
- :mod:`usvcore.paper.fit` (``usvcore reproduce --fit``): which reading of the paper's open
  settings (:mod:`usvcore.paper.readings`) reproduces Tables 2 and 3, its committed result
  ``data/fit.json`` and its report section (:mod:`usvcore.paper.fit_report`);
- :mod:`usvcore.paper.robustness` (``usvcore robustness``): the Monte Carlo study of the paper's
  three controllers over model uncertainty, sea state and measurement noise, and its report
  (:mod:`usvcore.paper.robustness_report`);
- :mod:`usvcore.paper.convergence`: MIAC of sampled-data control against the control period, on
  the paper's vessel and disturbance.

They are built on the library's public API (:func:`usvcore.simulate`,
:func:`usvcore.simulate_batch`, :func:`usvcore.identify`, ...); nothing in the library imports
them. ``import usvcore`` does not load this subpackage; ``usvcore.paper`` loads it (and none of
its modules) on first use. The old paths (``usvcore.reproduce``, ``usvcore.fit``,
``usvcore.robustness``, ``usvcore.robustness_report``, ``usvcore.convergence``) re-export their
public names for one release.
"""
