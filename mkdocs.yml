site_name: masv-xverify
site_description: Cross-verification of the MASV thrust-vector-control model against an independent multibody model
docs_dir: docs
site_dir: site
strict: true
exclude_docs: |
  hooks.py

theme:
  name: material
  font: false            # no web fonts: the site works offline and loads nothing from elsewhere
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.suggest

hooks:
  - docs/hooks.py

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: numpy
            docstring_options:
              warn_unknown_params: false
              warn_missing_types: false
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            members_order: source
            filters: ["!^_"]
            heading_level: 2
            show_signature_annotations: true
            separate_signature: true

markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.details
  - pymdownx.snippets:
      base_path: [.]
      check_paths: true

nav:
  - Home: index.md
  - User guide:
      - Concepts and formulations: guide/concepts.md
      - The checks V1-V13: guide/checks.md
      - Reading the report: guide/report.md
      - Input files: guide/inputs.md
      - Your own FE model: guide/import.md
      - Modelling choices: guide/choices.md
      - The Green Run: guide/greenrun.md
      - Sweeps: guide/sweeps.md
      - Correlation with test data: guide/correlate.md
  - Tutorials:
      - Simplex resonances: tutorials/simplex_resonances.md
      - MASV from modal data: tutorials/masv_margins.md
  - Reference:
      - Command line: reference/cli.md
      - results.json format: reference/results-json.md
      - "API: masv": reference/api/masv.md
      - "API: fem_models": reference/api/fem_models.md
      - "API: multibody": reference/api/multibody.md
      - "API: verification": reference/api/verification.md

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
