site_name: glass-guidance
site_description: GLASS standoff-inspection guidance for UAVs — library, simulators, paper reproduction
copyright: Copyright &copy; glass-guidance developers — MIT License
strict: true

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - navigation.indexes
    - content.code.copy
    - search.highlight
    - toc.follow
  palette:
    - scheme: default
      primary: indigo
      accent: teal

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Concepts:
      - Frames and conventions: concepts/frames.md
      - The GLASS law: concepts/glass-law.md
      - Errata and reference numbers: errata.md
  - Tutorials:
      - tutorials/index.md
      - Reproduce Table 2: tutorials/reproduce-table2.md
      - Your own structure: tutorials/own-structure.md
      - Tune and compare the laws: tutorials/tune-compare.md
      - Monte-Carlo sweep and Dask: tutorials/monte-carlo.md
      - Step-by-step guidance: tutorials/online-guidance.md
      - GLASS on RotorPy: tutorials/rotorpy.md
      - Missions, moving structures, wind estimate: tutorials/missions.md
      - Add a guidance law: tutorials/custom-law.md
      - Add a vehicle: tutorials/custom-vehicle.md
  - API reference:
      - reference/index.md
      - core: reference/core.md
      - geometry: reference/geometry.md
      - laws: reference/laws.md
      - vehicles: reference/vehicles.md
      - sim: reference/sim.md
      - online: reference/online.md
      - analysis: reference/analysis.md
      - planning: reference/planning.md
      - mavlink: reference/mavlink.md
      - io: reference/io.md
      - run: reference/run.md
      - sweep: reference/sweep.md
      - compare: reference/compare.md
      - plots: reference/plots.md
      - reproduce: reference/reproduce.md
      - cli: reference/cli.md
  - Architecture: architecture.md
  - Benchmarks: benchmarks.md
  - Changelog: changelog.md

hooks:
  - docs/hooks/api_modules.py

exclude_docs: |
  _readme_draft.md
  hooks/

markdown_extensions:
  - admonition
  - attr_list
  - def_list
  - md_in_html
  - tables
  - toc:
      permalink: true
  - pymdownx.details
  - pymdownx.highlight
  - pymdownx.inlinehilite
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            heading_level: 2
            members_order: source
            filters: ["!^_"]
            show_signature_annotations: true
            separate_signature: true
            merge_init_into_class: true
            show_if_no_docstring: false
