# The frbenv docs site: `pip install -e ".[docs]"`, then `mkdocs build --strict` (executes the three
# tutorials, a few minutes on 2 cores) or `mkdocs serve`. Everything is read from this repository:
# no web fonts, no CDN scripts; a broken link, a missing page or a public function without a
# docstring fails the strict build.
site_name: frbenv
site_description: Rotordynamic design of turbocharger rotors on floating ring bearings
docs_dir: docs
site_dir: site
strict: true
exclude_docs: |
  hooks/
  studies/

theme:
  name: material
  font: false                 # no Google Fonts fetch: the system fonts
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight
  palette:
    primary: blue grey

hooks:
  - docs/hooks/offline.py
  - docs/hooks/markdown.py
  - docs/hooks/changelog.py
  - docs/hooks/task_pages.py     # one generated page per benchmark task id

validation:
  omitted_files: warn         # every page of docs/ is in the nav
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.highlight
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true

plugins:
  - search
  - mkdocs-jupyter:
      include: ["tutorials/*.py"]
      # each tutorial runs once per build (CI's check that it works); DOCS_EXECUTE=false skips that
      # while editing text (the pages then show the code without outputs)
      execute: !ENV [DOCS_EXECUTE, true]
      allow_errors: false     # a failing cell fails the build
      include_source: true
      cache: false
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: ["."]
          options:
            docstring_style: numpy
            show_root_heading: true
            show_root_full_path: true
            show_submodules: false
            members_order: source
            filters: public
            show_if_no_docstring: false
            show_source: false
            show_signature_annotations: true
            separate_signature: true
            merge_init_into_class: true
            heading_level: 2
            extensions:
              - docs/hooks/griffe_public_docstrings.py:PublicDocstrings

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Your own rotor: design-file.md
  - Linear screening: linear.md
  - Run-ups and waterfalls: runup.md
  - Nonlinear landscape:
      - Overview: nonlinear.md
      - Bifurcation diagrams and maps: bifurcation.md
  - Bearing and film models:
      - Two film models: film-models.md
      - Thermal rings: thermal.md
      - Semi-floating rings: semi_floating.md
  - Design search:
      - Bayesian search: optimize.md
      - "The premise, measured": premise.md
      - Clusters: cluster.md
  - Environments:
      - Overview: rl.md
      - frbenv/ClearanceDesign-v0: envs/ClearanceDesign-v0.md
      - frbenv/ClearanceTuning-v0: envs/ClearanceTuning-v0.md
      - Benchmark tasks:
          - Overview: tasks.md
          - frbenv/Linear2D-v0: envs/tasks/Linear2D-v0.md
          - frbenv/Linear4DContextual-v0: envs/tasks/Linear4DContextual-v0.md
          - frbenv/Steady2D-v0: envs/tasks/Steady2D-v0.md
          - frbenv/SteadyContextual-v0: envs/tasks/SteadyContextual-v0.md
          - frbenv/MultiFidelity2D-v0: envs/tasks/MultiFidelity2D-v0.md
          - frbenv/Steady2DHeavyWheels-v0: envs/tasks/Steady2DHeavyWheels-v0.md
          - frbenv/Steady2DSAE30-v0: envs/tasks/Steady2DSAE30-v0.md
  - Agents and the RL benchmark: agents.md
  - Web interface: ui.md
  - frbenv for ROSS users: ross.md
  - Tutorials:
      - Your own rotor to a robust design: tutorials/own_rotor.py
      - A search study with a cost budget: tutorials/search_study.py
      - Reading a bifurcation diagram: tutorials/nonlinear_landscape.py
  - Validation:
      - What the tests check: validation.md
      - The paper and this code: paper-comparison.md
  - Performance:
      - Summary: performance.md
      - Measured results: results.md
  - Safety: safety.md
  - Architecture: architecture.md
  - API reference:
      - api/index.md
      - Designs, oils, errors: api/design.md
      - Linear screening: api/linear.md
      - Rotor, films, thermal: api/models.md
      - Run-ups and spectra: api/runup.md
      - Nonlinear landscape: api/bifurcation.md
      - Environments and objectives: api/envs.md
      - Benchmark tasks: api/tasks.md
      - Figures and the store: api/plots.md
      - surrogate: api/surrogate.md
      - agents: api/agents.md
      - ROSS interop: api/interop.md
  - Changelog: changelog.md
