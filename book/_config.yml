title: "porosph: growth and fragmentation of cm-sized dust aggregates"
author: porosph developers
copyright: "2026"
only_build_toc_files: true
execute:
  execute_notebooks: "off"   # papermill already executed them (porosph book)
sphinx:
  config:
    suppress_warnings: ["mystnb.unknown_mime_type"]
    html_show_copyright: false
    html_static_path: ["_static"]
    html_css_files: ["tables.css"]
    nb_render_markdown_format: myst  # Markdown outputs may hold directives (the findings boxes)
