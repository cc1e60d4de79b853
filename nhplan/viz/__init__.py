"""Beside the solver: plots and the Meshcat animation read results, they never drive them.

* :mod:`~nhplan.viz.plots` -- the matplotlib figures of a run (paths, controls, states, errors);
* :mod:`~nhplan.viz.meshcat_export` -- ``animation.html``, composed of
  :mod:`~nhplan.viz.scene` (what is drawn: links, floor grid, obstacles, paths, motion tracks,
  as meshcat commands) and :mod:`~nhplan.viz.page` (the offline page from the package file
  ``templates/page.html``); :mod:`~nhplan.viz.meshcat_import` imports meshcat without its
  server;
* :mod:`~nhplan.viz.names` -- the inverses' names and colours;
* :mod:`~nhplan.viz.server` -- ``nhplan view``: a run folder's page served on 127.0.0.1.
"""
