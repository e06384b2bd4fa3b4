"""thesislib: the library behind the reproducible companion to the thesis
*Deep Learning for Object Relationships: Applications to Road Safety and Bin Picking*.

One module per idea; the topics are subpackages:

- :mod:`thesislib.binpicking` -- bin picking in clutter (Chapter 3);
- :mod:`thesislib.graphs` -- directed obstruction graphs, their encodings and metrics (3.1, 3.3, 3.5);
- :mod:`thesislib.projection` -- projected distances under rigid motions (Section 4.3);
- :mod:`thesislib.spherical` -- spherical CNNs on the CPU (Sections 2.4 and 4.4);
- :mod:`thesislib.traffic` -- distances between vehicles in wide-angle video (Chapter 4);
- :mod:`thesislib.camera` -- The wide-angle camera of Chapter 4, shared by the projection notebook
  and the traffic simulator;
- :mod:`thesislib.arguments` -- Checks of arguments that every module shares: one wording of the error,
  naming the parameter and what is allowed, raised before any work starts;
- :mod:`thesislib.claims` -- The thesis's quantitative claims, each set beside what our notebooks
  measured;
- :mod:`thesislib.codehash` -- Which thesislib source files a module depends on, and one hash of
  them;
- :mod:`thesislib.jobs` -- Independent runs as jobs whose outputs are folders: on this machine, or on
  a SLURM cluster (submitit);
- :mod:`thesislib.lazy` -- Public names of a package that load on first use (PEP 562), so that
  importing a light part of the package (its chapter object) does not import the heavy ones (torch,
  pybullet);
- :mod:`thesislib.notebook` -- The one setup call of every notebook: its parameters checked, its run
  opened, seeds set, its device, executor and folders;
- :mod:`thesislib.options` -- The notebook-level options of the chapter objects, and the executor
  options every notebook accepts;
- :mod:`thesislib.parallel` -- Independent training runs side by side: one process per core, one
  thread per process;
- :mod:`thesislib.profiles` -- Run profiles, the chapter objects' generic machinery, and parameter
  validation;
- :mod:`thesislib.typed_results` -- Typed views of a results file's metrics below their top level, for the
  schemas of the chapter objects: what the claims read, checked when a results file is;
- :mod:`thesislib.reproducibility` -- Seeding and device choice, shared by every notebook;
- :mod:`thesislib.results` -- Results files of the notebooks, written atomically with their
  provenance;
- :mod:`thesislib.shards` -- Sharded, resumable generation of simulated data sets (used by the bin
  and traffic simulators);
- :mod:`thesislib.simulator` -- PyBullet, imported once without the build-time banner that it prints
  on the C level (to standard error, which the book shows as a cell's output: every notebook that
  simulates opened with it). Modules that simulate import ``pybullet`` from here; anything else
  pybullet writes stays visible;
- :mod:`thesislib.stats` -- Comparisons of two arms (models, settings, estimators) with an effect,
  its interval and a verdict;
- :mod:`thesislib.style` -- The one plotting style of the book: opaque backgrounds, readable sizes,
  one palette.
"""

__version__ = "0.1.0"
