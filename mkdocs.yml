# The documentation site: `mkdocs build --strict` (the `docs` extra), in CI after the tests.
site_name: prrr
site_description: Analysis and physics-validated simulation of 3-RRR and 3-PRRR planar parallel manipulators
docs_dir: docs
site_dir: site
strict: true
exclude_docs: |
  examples/
  hooks.py

theme:
  name: material
  font: false  # no web fonts: the site is read offline as well
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight

hooks:
  - docs/hooks.py

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: ["."]
          options:
            docstring_style: google
            show_source: false
            show_root_heading: true
            show_root_full_path: false
            members_order: source
            show_signature_annotations: true
            separate_signature: true
            filters: ["!^_"]
            heading_level: 2

markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true

validation:
  nav:
    omitted_files: warn
    not_found: warn
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Tutorials:
      - The paper's study: tutorials/paper-study.md
      - Your own machine and path: tutorials/own-machine.md
      - Limits the optimiser keeps: tutorials/limits.md
      - A machine that moves: tutorials/moving.md
      - Workspace maps: tutorials/workspace-maps.md
      - Design sweeps, local and on Dask: tutorials/sweeps.md
      - From Python: tutorials/python.md
  - Reference:
      - Experiment files: reference/experiment-files.md
      - Commands: reference/commands.md
      - Results folders: reference/outputs.md
      - Python API: reference/api.md
      - Analysis functions: reference/core.md
  - Background:
      - Conventions: conventions.md
      - The MuJoCo checks: mujoco-checks.md
      - Benchmarks and the reproduction report: benchmarks.md
      - Architecture: architecture.md
  - Results:
      - Reproduction report: reproduction.md
      - Benchmarks: benchmark-results.md
