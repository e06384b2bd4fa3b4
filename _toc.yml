format: jb-book
root: book/intro
parts:
  - caption: "Chapter 3 — bin picking in clutter"
    chapters:
      - file: book/chapter3
        sections:
          - file: notebooks/01_graph_metrics
          - file: notebooks/02_bin_scenes
          - file: notebooks/03_relationship_models
          - file: notebooks/09_picking_order
  - caption: "Chapter 4 — distances between vehicles"
    chapters:
      - file: book/chapter4
        sections:
          - file: notebooks/04_projection_invariance
          - file: notebooks/05_spherical_disks
          - file: notebooks/06_vehicle_distances
          - file: notebooks/07_spherical_distances
          - file: notebooks/08_close_calls
  - caption: Using the companion
    chapters:
      - file: book/reproduce
      - file: book/thesis_vs_reproduction
      - file: book/notation
      - file: book/contributing
      - file: book/api
      - file: book/bibliography
      - file: book/cite
