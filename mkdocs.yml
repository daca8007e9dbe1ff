site_name: pinik
site_description: Global inverse kinematics for any serial chain from a URDF, built on Pinocchio
docs_dir: docs
site_dir: site
# plain .html pages, so site/index.html also works opened from disk
use_directory_urls: false
strict: true
exclude_docs: |
  griffe_sphinx_roles.py

theme:
  name: material
  font: false            # no web fonts: the site works offline
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
  palette:
    primary: indigo

extra_css:
  - stylesheets/extra.css

markdown_extensions:
  - admonition
  - attr_list
  - md_in_html
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.inlinehilite
  - pymdownx.superfences
  - pymdownx.details

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            extensions:
              - docs/griffe_sphinx_roles.py:SphinxRoles   # :func:`x` roles -> links
            docstring_style: google
            docstring_options:
              warn_missing_types: false   # types come from the signatures
            filters: public
            members_order: source
            show_source: false
            show_root_heading: true
            show_signature_annotations: true
            separate_signature: true
            merge_init_into_class: true
            show_if_no_docstring: false
            heading_level: 2

validation:
  anchors: warn          # a link to a missing #anchor fails the strict build

nav:
  - Home: index.md
  - User guide:
      - Installation: guide/installation.md
      - Robots, targets and presets: guide/targets.md
      - Solving a target: guide/solving.md
      - Exact answers (closed form): guide/closed-form.md
      - Several targets at once: guide/several-targets.md
      - Paths: guide/paths.md
      - Hands and grasps: guide/hands.md
      - Transport: guide/transport.md
      - Batches and Dask: guide/batch.md
      - Reachability maps: guide/reachability.md
      - Design analysis: guide/design.md
      - Worlds and obstacles: guide/world.md
      - Collision-free IK: guide/collisions.md
      - The command line: guide/cli.md
      - The demo and scenes: guide/demo.md
      - Looking at results: guide/viewing.md
      - Looking at paths and grasps: guide/viewing-paths.md
      - How it works: guide/method.md
      - How the code is organised: guide/house.md
  - API reference:
      - pinik: reference/pinik.md
      - pinik.ik.targetset: reference/targetset.md
      - pinik.path.ladder: reference/ladder.md
      - pinik.apps.transport: reference/transport.md
      - pinik.apps.treegrasp: reference/treegrasp.md
      - pinik.viz: reference/viz.md
      - pinik.search.minimize: reference/search.md
      - pinik.collision.world: reference/world.md
      - pinik.collision.model: reference/clearance.md
      - pinik.collision.selfpairs: reference/selfpairs.md
      - pinik.kernels.jit: reference/kernels.md
  # the reports are written by scripts/bench_*.py; they are included unchanged
  - Benchmarks:
      - Single targets: bench_ik.md
      - Closed form against EAIK: bench_closed_form.md
      - Paths: bench_paths.md
      - Hands: bench_hands.md
      - Batches: bench_batch.md
      - Design analysis: bench_design.md
      - Reachability maps: bench_reach.md
      - Time limits: bench_limits.md
      - Unreachable targets: bench_unreachable.md
      - Collision-free IK: bench_collision.md
      - One collision check: bench_checks.md
      - Several targets at once: bench_multi.md
