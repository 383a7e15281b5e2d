site_name: spherebot-mj
site_description: Does a geometric controller for a rolling spherical robot survive contact physics?
repo_url: https://github.com/spherebot-mj/spherebot-mj
edit_uri: ""
docs_dir: docs
strict: true
nav:
  - Home: index.md
  - Python: python.md
  - Commands: commands.md
  - Scenarios: scenarios.md
  - Sweeps: sweeps.md
  - Control laws: laws.md
  - What the robot knows: sensing.md
  - Results: results.md
  - Performance: performance.md
  - Development: development.md
  - API reference: api.md
theme:
  name: mkdocs
markdown_extensions:
  - tables
  - toc:
      permalink: true
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: google
            show_source: false
            show_root_heading: true
            show_root_full_path: false
            members_order: source
            merge_init_into_class: true
            show_signature_annotations: true
            separate_signature: true
            filters: ["!^_"]
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
