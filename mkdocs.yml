site_name: r2m2-pin
site_description: VTVL reusable launch vehicles as articulated multibody systems on Pinocchio
docs_dir: docs
site_dir: site
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: ["."]
          options:
            show_source: false
            show_root_heading: true
            members_order: source
            docstring_style: numpy
markdown_extensions:
  - tables
  - admonition
  - toc:
      permalink: true
validation:
  links:
    absolute_links: warn
    unrecognized_links: warn
    anchors: warn
nav:
  - Getting started: index.md
  - The vehicle spec: vehicle-spec.md
  - Scenarios and phases: scenarios.md
  - The return mission: return-mission.md
  - Landing legs: legs.md
  - Slosh and bending: slosh-bending.md
  - Linear analysis: linear-analysis.md
  - Campaigns: campaigns.md
  - Flight software: flight-software.md
  - Command line: cli.md
  - Python API: python-api.md
  - API reference: reference.md
  - Examples: examples.md
  - How the dynamics work: dynamics.md
  - Modules: modules.md
  - Verification: verification.md
  - Performance: performance.md
