site_name: handsynth
site_description: Precision manipulation workspaces of three-fingered robot hands (Borràs & Dollar)
docs_dir: docs
site_dir: build/site
theme:
  name: readthedocs
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Hand files: hand-files.md
  - Tutorial: tutorial.md
  - The model: model.md
  - Reproducing the paper: reproduction.md
  - Robotics interop: interop.md
  - Design optimization: optimization.md
  - Seeing a workspace: explorer.md
  - Command-line reference: cli.md
  - API reference: api.md
  - Glossary: glossary.md
  - Citing: citation.md
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            members_order: source
            separate_signature: true
            filters: ["!^_"]
markdown_extensions:
  - toc:
      permalink: true
  - admonition
