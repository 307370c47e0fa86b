site_name: waveabsorb
site_description: Wave-absorbing vibration control of flexible beams (after Strong, 1994)
docs_dir: docs
strict: true

theme:
  name: material
  # The site works offline: no web fonts from Google (the system's fonts instead).
  font: false
  features:
    - content.code.copy
    - navigation.sections

markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences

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
            show_signature_annotations: true
            separate_signature: true

nav:
  - Home: index.md
  - Tutorial: tutorial.md
  - Chapters:
      - Waves and the H∞ design: waves.md
      - Weighted design, noncollocated sensor: design.md
      - The exact beam: exact.md
      - The experiment, emulated: experiment.md
      - A design for the lab set: lab_design.md
      - Frames and trusses: structures.md
      - A modal model as the plant: modal.md
      - Calibration: calibration.md
      - Deploying the controller: deploy.md
      - Limits: limits.md
      - The report and the explorer: explore.md
  - API reference:
      - Facade (waveabsorb): api/facade.md
      - Configuration: api/config.md
      - Beam: api/beam.md
      - Waves: api/waves.md
      - Controllers: api/controllers.md
      - Modal model: api/modal.md
      - Plant: api/plant.md
      - Loop: api/loop.md
      - Simulate: api/simulate.md
      - Experiment: api/experiment.md
      - Export: api/export.md
      - Structure: api/structure.md
      - Calibration: api/calibrate.md
      - Report: api/report.md
      - Explorer: api/explore.md
