# The documentation site: `mkdocs build --strict` (CI builds it; a broken reference fails).
site_name: lmpnet
site_description: Disordered elastic networks relaxed and sheared with LAMMPS, cross-checked against numpy/scipy.
repo_name: lmpnet
docs_dir: docs
theme:
  name: material
  features: [navigation.sections, content.code.copy]
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: ["."]
          options:
            docstring_style: google
            docstring_options:
              # The docstrings group parameters ("seed, nx, ny: ...") and type them in the
              # signature: griffe's per-name warnings are not errors of the documentation.
              warn_unknown_params: false
              warn_missing_types: false
            show_source: false
            show_root_heading: true
            members_order: source
            merge_init_into_class: true
nav:
  - Overview: index.md
  - Concepts: concepts.md
  - Command line, scenes, store: scenes.md
  - The results store: store.md
  - Your own network: own-network.md
  - The paper and lmpnet: figures/REPRODUCTION.md
  - Results: figures/RESULTS.md
  - Beyond the paper: extensions.md
  - Accuracy, cost and scale: performance.md
  - LAMMPS: lammps.md
  - LAMMPS notes: lammps-notes.md
  - Tests: testing.md
  - Layout: layout.md
  - API:
      - Networks: api/network.md
      - Generators: api/generate.md
      - Spring laws: api/springs.md
      - Relaxation: api/relaxation.md
      - Shear and stress: api/shear.md
      - Analysis: api/analysis.md
      - Networks from elsewhere: api/readers.md
      - Scenes, runs and the store: api/scenes.md
