site_name: usvcore
site_description: Simulation and control of unmanned surface vessels, with a Rust core
repo_name: usvcore
docs_dir: docs
site_dir: site
strict: true
exclude_docs: |
  hooks/

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
  palette:
    - scheme: default
      primary: indigo

nav:
  - Home: index.md
  - Getting started: getting_started.md
  - Custom trajectories: custom_trajectories.md
  - Guides:
      - Beyond the paper: beyond_the_paper.md
      - Batches and lanes: batches.md
      - Path following (underactuated): path_following.md
      - Surge and heading laws: surge_heading.md
      - Your own control law: user_laws.md
      - Linear design (LQR on the plant): linear_design.md
      - Watching a run (animations): animation.md
      - Observer design and certificates: observer_design.md
      - Reliability: reliability.md
      - Architecture: architecture.md
      - Fuzzing: fuzzing.md
  - API reference:
      - api/index.md
      - Simulation: api/simulation.md
      - Vessel, disturbance, environment: api/models.md
      - Controllers, actuators, sampling: api/control.md
      - User control laws: api/laws.md
      - Path following: api/path_following.md
      - Trajectories: api/trajectory.md
      - Linear models, identification, design: api/design.md
      - Robustness and sweeps: api/robustness.md
      - Plant stepping, Gymnasium: api/plant.md
      - Tables and DataFrames: api/tables.md
      - Reproduction: api/reproduce.md
      - Plots: api/plots.md
      - Errors: api/errors.md

markdown_extensions:
  - admonition
  - attr_list
  - md_in_html
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences

plugins:
  - search
  # Runs the ```python exec="on"``` blocks while the site is built: the examples' output on
  # the pages is the output of the installed usvcore, and a failing example fails the build.
  - markdown-exec
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          # griffe reads the sources in python/ (static analysis); the compiled usvcore._core,
          # which is not there in a clone, it inspects in the installed package.
          paths: [python]
          options:
            extensions:
              - docs/hooks/griffe_numpydoc.py:NumpydocForMkdocs
            docstring_style: numpy
            docstring_section_style: table
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            members_order: source
            merge_init_into_class: true
            separate_signature: true
            show_signature_annotations: true
            signature_crossrefs: true
            filters: ["!^_"]
            heading_level: 2
