# The sharewalk documentation site: `mkdocs build --strict` (to ./site) or `mkdocs serve -a 127.0.0.1:8000`.
# The reference pages (strategies, walkers, scenario keys, experiments, CLI, API) are generated
# at build time by docs/hooks.py from the code; nothing generated is committed. No network is
# used at build or view time: no web fonts, no CDN assets, no plugin that fetches.
site_name: sharewalk
site_description: Authority-sharing control of assistive robotic walkers
docs_dir: docs
use_directory_urls: true
strict: true

exclude_docs: |
  /hooks.py
  /griffe_roles.py
  __pycache__/

hooks:
  - docs/hooks.py

theme:
  name: material
  font: false           # no Google Fonts: the system fonts
  features:
    - navigation.indexes
    - navigation.sections
    - navigation.top
    - content.code.copy
    - toc.follow
  palette:
    - scheme: default
      toggle: {icon: material/brightness-4, name: dark mode}
    - scheme: slate
      toggle: {icon: material/brightness-7, name: light mode}

plugins:
  - search                 # a local index (lunr), nothing fetched
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: numpy
            docstring_options:
              # many docstrings describe parameters in prose rather than in sections
              warn_unknown_params: false
              warn_missing_types: false
            extensions:
              - docs/griffe_roles.py:SphinxRoles
            show_root_heading: true
            show_root_full_path: false
            show_source: false
            show_bases: true
            show_signature_annotations: true
            separate_signature: true
            signature_crossrefs: true
            merge_init_into_class: true
            members_order: source
            filters: ["!^_"]
            heading_level: 2
            show_symbol_type_heading: true
            show_symbol_type_toc: true

markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight:
      anchor_linenums: false
  - pymdownx.inlinehilite
  - pymdownx.superfences
  - pymdownx.details
  - pymdownx.snippets:
      base_path: [docs]
      check_paths: true    # a missing tutorial script fails the build

# Sections whose entry is a generated index page get their generated pages appended by
# docs/hooks.py (strategies, walkers, scenario keys, API reference).
nav:
  - Home: index.md
  - Scenario files:
      - Single walker: scenario-files.md
      - Group of walkers: group-scenarios.md
  - Tutorials:
      - tutorials/index.md
      - Simulate a scenario: tutorials/simulate_scenario.md
      - Build from parts: tutorials/from_parts.md
      - A group of walkers: tutorials/group.md
  - Strategies: reference/strategies/index.md
  - Walkers: reference/walkers/index.md
  - Scenario keys: reference/keys/index.md
  - Experiments: experiments.md
  - Command line: cli.md
  - API reference: api/index.md
