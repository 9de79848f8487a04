site_name: robokin
site_description: Robot arm kinematics in product-of-exponentials form (Modern Robotics, ch. 4–6)
repo_name: robokin
strict: true
theme:
  name: readthedocs
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Concepts and conventions: concepts.md
  - Robot descriptions (URDF): urdf.md
  - Inverse kinematics: ik.md
  - Analytic derivations: analytic.md
  - More closed-form families: families.md
  - Paths and time scaling: paths.md
  - Collisions: collision.md
  - Reachability maps: workspace.md
  - Viewer: viewer.md
  - Command line: cli.md
  - Examples: examples.md
  - Benchmarks: benchmarks.md
  - robokin and its peers: peers.md
  - Compiled kernels (numba): compiled.md
  - API reference:
      - robokin: api/robokin.md
      - robokin.robots: api/robots.md
      - robokin (URDF): api/urdf.md
      - robokin.paths: api/paths.md
      - robokin.ik: api/ik.md
      - robokin.ik.analytic: api/analytic.md
      - More closed-form families: api/families.md
      - robokin.collision: api/collision.md
      - robokin.workspace: api/workspace.md
      - robokin.viz: api/viz.md
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.arithmatex:
      generic: true
  - pymdownx.superfences
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: ["."]
          options:
            docstring_style: google
            show_source: false
            show_root_heading: true
            members_order: source
            merge_init_into_class: true
            show_signature_annotations: true
            separate_signature: true
extra_javascript:
  - javascripts/mathjax.js
  - https://cdn.jsdelivr.net/npm/mathjax@3/es5/tex-mml-chtml.js
