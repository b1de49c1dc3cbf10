site_name: walktune
site_description: A workbench for dynamic walking controllers, Braun & Goldfarb (2009) reimplemented, with tunable gains
docs_dir: docs
site_dir: results/site
strict: true
exclude_docs: |
  _hooks/
hooks:
  - docs/_hooks/generated_pages.py
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
markdown_extensions:
  - tables
  - admonition
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
  - mdx_truly_sane_lists:   # nested lists indented by 2 spaces, as the README writes them
      nested_indent: 2
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: null
            show_source: false
            members_order: source
            show_signature_annotations: true
            separate_signature: true
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - A tour: tour.md
  - The paper against walktune: paper.md
  - The physics: physics.md
  - The model's conventions: model.md
  - The ground: ground.md
  - Reproduction report: reproduction/REPORT.md
  - Tuning: tuning.md
  - Study reports: report.md
  - Stability: stability.md
  - Exact derivatives: exact-derivatives.md
  - Robustness: robustness.md
  - Optimisation: optimisation.md
  - Pareto fronts: pareto.md
  - Speed library: speed-library.md
  - On a robot: robot.md
  - Scale-out on PostgreSQL: scale-out.md
  - File formats: file-formats.md
  - Benchmarks: benchmarks.md
  - Developer guide: developer.md
  - Command-line reference: cli.md
  - Python API: api.md
