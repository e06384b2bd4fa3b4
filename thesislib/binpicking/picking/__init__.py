"""Picking in the simulator (notebook 09, beyond the thesis): the policies' names, an episode of
lifting objects until the target comes free, and the episodes as jobs.

Its modules:

- :mod:`thesislib.binpicking.picking.budget` -- planning at a fixed removal budget, each model's
  likeliest ancestors of the target;
- :mod:`thesislib.binpicking.picking.clusters` -- which episodes belong to one scene (numpy only);
- :mod:`thesislib.binpicking.picking.dose` -- errors injected into the true graph near and far from
  the target (the dose–response);
- :mod:`thesislib.binpicking.picking.episodes` -- Notebook 09's picking episodes as jobs
  (:mod:`thesislib.jobs`): a job plays every policy on a few of notebook 03's test scenes, so that
  the episodes run side by side here, or on a cluster; and the notebook's steps, from reading
  notebook 03's models to the episodes played;
- :mod:`thesislib.binpicking.picking.figures` -- The figure of notebook 09: each policy's success
  against the objects it removed, and its disturbance, in the book's palette;
- :mod:`thesislib.binpicking.picking.policies` -- The names of notebook 09's picking policies,
  without the simulator: the chapter object and the summaries read them without importing pybullet
  or torch;
- :mod:`thesislib.binpicking.picking.removal` -- the removals a graph asks for before a target;
- :mod:`thesislib.binpicking.picking.report` -- What notebook 09 reports from its episodes: the
  policies' scores, their comparisons (the questions they answer), success by group, the tables;
- :mod:`thesislib.binpicking.picking.simulation` -- Does a predicted obstruction graph help a robot
  pick? Episodes in the physics simulator (notebook 09, beyond the thesis).
"""
