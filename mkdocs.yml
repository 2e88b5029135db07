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
  - Gallery:
      - From a design to MuJoCo: gallery/design-to-mujoco.py
      - Your hand against the presets: gallery/your-hand-vs-presets.py
  - The model: model.md
  - Reproducing the paper: reproduction.md
  - Robotics interop: interop.md
  - Design optimization: optimization.md
  - Seeing a workspace: explorer.md
  - Moving the object: manipulation.md
  - Command-line reference: cli.md
  - API reference:
      - Overview: api/index.md
      - "Designs and conventions":
          - handsynth.design: api/handsynth.design.md
          - handsynth.grid: api/handsynth.grid.md
      - "Hands: geometry, actuation, files":
          - handsynth.hands: api/handsynth.hands.md
          - handsynth.hands.hand: api/handsynth.hands.hand.md
          - handsynth.hands.actuation: api/handsynth.hands.actuation.md
          - handsynth.hands.handfile: api/handsynth.hands.handfile.md
          - handsynth.hands.published: api/handsynth.hands.published.md
      - "The model: kinematics, Jacobians, statics, stability":
          - handsynth.model: api/handsynth.model.md
          - handsynth.model.kinematics: api/handsynth.model.kinematics.md
          - handsynth.model.jacobian: api/handsynth.model.jacobian.md
          - handsynth.model.statics: api/handsynth.model.statics.md
          - handsynth.model.stability: api/handsynth.model.stability.md
      - "Workspaces: the engines":
          - handsynth.engines: api/handsynth.engines.md
          - handsynth.engines.result: api/handsynth.engines.result.md
          - handsynth.engines.pose_kernel: api/handsynth.engines.pose_kernel.md
      - "Moving the object: paths, reach":
          - handsynth.manipulate: api/handsynth.manipulate.md
          - handsynth.manipulate.paths: api/handsynth.manipulate.paths.md
          - handsynth.manipulate.reach: api/handsynth.manipulate.reach.md
          - handsynth.manipulate.system: api/handsynth.manipulate.system.md
          - handsynth.manipulate.checks: api/handsynth.manipulate.checks.md
      - "Sweeps":
          - handsynth.sweep.spec: api/handsynth.sweep.spec.md
          - handsynth.sweep.runner: api/handsynth.sweep.runner.md
          - handsynth.sweep.cluster: api/handsynth.sweep.cluster.md
          - handsynth.sweep.store: api/handsynth.sweep.store.md
      - "Optimization":
          - handsynth.optimize.spec: api/handsynth.optimize.spec.md
          - handsynth.optimize.model: api/handsynth.optimize.model.md
          - handsynth.optimize.result: api/handsynth.optimize.result.md
          - handsynth.optimize.runner: api/handsynth.optimize.runner.md
          - handsynth.optimize.report: api/handsynth.optimize.report.md
      - "Browser views":
          - handsynth.viz.views: api/handsynth.viz.views.md
          - handsynth.viz.figures: api/handsynth.viz.figures.md
          - handsynth.viz.html: api/handsynth.viz.html.md
          - handsynth.viz.explore: api/handsynth.viz.explore.md
          - handsynth.viz.motion: api/handsynth.viz.motion.md
      - "Report and the paper's numbers":
          - handsynth.report.summary: api/handsynth.report.summary.md
          - handsynth.report.sensitivity: api/handsynth.report.sensitivity.md
          - handsynth.report.holding: api/handsynth.report.holding.md
          - handsynth.report.paper: api/handsynth.report.paper.md
      - "Files":
          - handsynth.io: api/handsynth.io.md
      - "Robotics interop (URDF, MJCF, samples, MuJoCo)":
          - handsynth.interop.export: api/handsynth.interop.export.md
          - handsynth.interop.urdf_import: api/handsynth.interop.urdf_import.md
          - handsynth.interop.samples: api/handsynth.interop.samples.md
          - handsynth.interop.mujoco_check: api/handsynth.interop.mujoco_check.md
          - handsynth.interop.mujoco_replay: api/handsynth.interop.mujoco_replay.md
  - Glossary: glossary.md
  - Citing: citation.md
hooks:
  - docs/hooks/roles.py
plugins:
  - search
  - mkdocs-jupyter:
      include: ["gallery/*.py"]
      execute: true
      allow_errors: false
      include_source: true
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
