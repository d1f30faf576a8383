site_name: pmp_schema
site_description: A Passive Motion Paradigm body schema for any URDF robot, with DARWIN's concept, action and reasoning layers
docs_dir: docs
strict: true
exclude_docs: |
  hooks/

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - navigation.indexes
    - content.code.copy
    - search.highlight
  palette:
    primary: indigo

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - User guide:
      - The body schema and its modes: body-schema.md
      - Fields of your own: fields.md
      - Many reaches and maps: maps.md
      - Poses: poses.md
      - Collisions: collisions.md
      - Concepts and pushing: concepts.md
      - Reasoning: reasoning.md
      - Pictures and the viewer: pictures.md
      - Robots: robots.md
      - The command line: cli.md
      - Kinematics checks for your tests: testing.md
  - Examples:
      - Gallery: gallery.md
      - Quickstart notebook: quickstart.ipynb
  - The paper and the code:
      - Paper to code: paper-to-code.md
      - Fidelity to the paper: fidelity.md
  - Contributing: contributing.md
  - API reference: api/index.md
  - Changelog: changelog.md

hooks:
  - docs/hooks/api_pages.py
  - docs/hooks/gallery.py
  - docs/hooks/notebook.py

plugins:
  - search
  - mkdocs-jupyter:
      include: ["*.ipynb"]
      execute: false
      include_source: true
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: google
            docstring_options:
              warn_missing_types: false
            show_if_no_docstring: true
            heading_level: 1
            extensions:
              - docs/hooks/griffe_roles.py:SphinxRoles
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            members_order: source
            filters: ["!^_"]
            show_submodules: false
            merge_init_into_class: true
            separate_signature: true
            show_signature_annotations: true
            signature_crossrefs: true
            scoped_crossrefs: true
            relative_crossrefs: true
            show_symbol_type_heading: true
            show_symbol_type_toc: true
            docstring_section_style: table

markdown_extensions:
  - admonition
  - attr_list
  - md_in_html
  - tables
  - toc:
      permalink: true
  - pymdownx.details
  - pymdownx.highlight
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true

validation:
  nav:
    omitted_files: warn
    not_found: warn
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn
