# The documentation site: `mkdocs build --strict` (warnings are errors; CI runs it in .ci/run), `mkdocs serve`
# to browse it while writing. Pages are in docs/; the scenario key table is generated at build time from the
# config schema by tools/docs_hooks.py, the API pages from the docstrings by mkdocstrings.
site_name: vsredund
site_description: Redundancy-based visual servoing with the large projection operator (Marey & Chaumette, ICRA 2010)
docs_dir: docs
site_dir: site
strict: true

theme:
  name: material
  features:
    - navigation.sections
    - navigation.indexes
    - content.code.copy
    - search.suggest

hooks:
  - tools/docs_hooks.py

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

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

plugins:
  - search
  - autorefs
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            extensions:
              - tools/griffe_sphinx_roles.py:SphinxRoles
            docstring_style: google
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            members_order: source
            filters: ["!^_"]
            show_signature_annotations: true
            separate_signature: true
            merge_init_into_class: true

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Tutorials:
      - tutorials/index.md
      - Your own secondary task: tutorials/secondary-task.md
      - Your own feature task: tutorials/feature-task.md
      - Your own robot folder: tutorials/robot-folder.md
      - A sweep and its report: tutorials/sweep.md
      - Watching a run in the browser: tutorials/web-viewer.md
  - Concepts:
      - The paper's equations in the code: concepts/equations.md
      - Conventions: concepts/conventions.md
      - Architecture: concepts/architecture.md
  - Reference:
      - Command line: reference/cli.md
      - Scenario file format: reference/scenario-format.md
      - Glossary of metrics and columns: reference/glossary.md
      - Bundled scenarios, measured: reference/scenarios.md
      - Performance and engines: reference/performance.md
      - Sweeps, measured: reference/sweeps.md
      - Golden files: reference/golden-files.md
      - Mutation testing: reference/mutation.md
      - Development: reference/development.md
  - API:
      - api/index.md
      - Running scenarios: api/run.md
      - Scenarios (config): api/config.md
      - Control (the paper): api/control.md
      - Vision tasks: api/vision.md
      - The servo loop: api/servo.md
      - Sweeps: api/sweep.md
