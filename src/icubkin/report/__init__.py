"""Reproductions of the seed's experiments (chapter 6), as data and as text: ``icubkin reproduce``.

- :mod:`.experiments`: one module per experiment (its run, its figures, its section) and
  :data:`~icubkin.report.experiments.REGISTRY`, them all in the page's order;
- :mod:`.common`: what they share (the robot, :class:`~.common.Settings`, :class:`~.common.Results`,
  :class:`~.common.Experiment`); :mod:`.plotting`, :mod:`.formatting`, :mod:`.document`, :mod:`.progress`:
  how figures, numbers, pages and progress are drawn;
- :mod:`.reproduce` runs the registry, :mod:`.render` writes the page (HTML and Markdown).
"""
