"""The simulated intersection of Chapter 4 (thesis Sections 4.1-4.2, CARLA replaced by PyBullet):
frames, boxes and their noise, the frames written in shards, cameras whose pose changes (notebook
07), the closest distance between vehicles, and the traffic over time (notebook 08).

Its modules:

- :mod:`thesislib.traffic.sim.boxes` -- 2D boxes of vehicles and the thesis's box-noise model
  (Section 4.5);
- :mod:`thesislib.traffic.sim.frames` -- Simulated intersection frames, written in shards (notebooks
  06 and 07; thesis Sections 4.1-4.2);
- :mod:`thesislib.traffic.sim.movements` -- Traffic through the simulated crossing over time:
  turning movements, yielding and close calls (beyond the thesis, notebook 08);
- :mod:`thesislib.traffic.sim.pose_vectors` -- A camera's pose as the five numbers a shard of frames
  stores, and the camera back from them (shared by frames and poses);
- :mod:`thesislib.traffic.sim.poses` -- Cameras whose pose changes from frame to frame (notebook
  07), in pose sets that never overlap;
- :mod:`thesislib.traffic.sim.scene` -- Simulated wide-angle intersections (thesis Sections 4.1-4.2,
  CARLA replaced by PyBullet);
- :mod:`thesislib.traffic.sim.separation` -- The closest distance between two vehicles' oriented 3D
  boxes (beyond the thesis, Section 4.5);
- :mod:`thesislib.traffic.sim.sequences` -- Sequences of the simulated crossing seen by the corner
  camera, with their close calls (beyond the thesis, notebook 08).
"""
