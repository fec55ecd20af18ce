# The documentation site: `make docs` checks the results pages (docs/gen_results.py) and builds
# it into site/ with `mkdocs build --strict`, so a broken link or reference fails the build.
site_name: humanoid-crawl
site_description: Evolved locomotion controllers for an articulated humanoid (Rosen 2008), as a Gymnasium/PyBullet benchmark.
docs_dir: docs
site_dir: site
# no site_url: the built site opens from its folder (file:// links end in index.html)
use_directory_urls: false
exclude_docs: |
  gen_results.py
  __pycache__/

theme:
  name: material
  font: false  # the system's fonts: the site fetches nothing from outside (and opens offline)
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.suggest

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Writing an optimiser: writing-an-optimiser.md
  - The environment: environment.md
  - Comparing optimisers:
      - The harness and the report: comparing.md
      - Fairness rule: fairness.md
      - Robustness: robustness.md
  - Directed motion and navigation: navigation.md
  - Sensor nodes: sensors.md
  - The MuJoCo twin: mujoco.md
  - Exporting gaits: export.md
  - Reproducing the paper: reproducing.md
  - Results:
      - results/index.md
      - quick-paper: results/quick-paper.md
      - quick-robust: results/quick-robust.md
      - quick-sensory: results/quick-sensory.md
      - flat-5-generations: results/flat-5-generations.md
      - paper-figures-small: results/paper-figures-small.md
      - Sweeps: results/sweeps.md
      - paper-budget: results/paper-budget.md
      - paper-budget-v2: results/paper-budget-v2.md
      - sample-efficiency: results/sample-efficiency.md
      - robust-paper-scale: results/robust-paper-scale.md
      - four-bodies: results/four-bodies.md
      - steer-vs-rl: results/steer-vs-rl.md
      - paper-figures: results/paper-figures.md
      - flail-100nm: results/flail-100nm.md
      - sensor-scales: results/sensor-scales.md
      - Transfer to MuJoCo: results/transfer.md
  - Benchmarks: benchmarks.md
  - Trust and safety: trust.md
  - API reference:
      - api/index.md
      - The environment: api/env.md
      - The framework: api/optimizers.md
  - Changelog: changelog.md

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
      handlers:
        python:
          paths: ["."]
          options:
            docstring_style: sphinx
            show_source: false
            show_root_heading: true
            show_signature_annotations: true
            members_order: source
            merge_init_into_class: true

validation:
  links:
    not_found: warn
    absolute_links: warn
    unrecognized_links: warn
