"""Views of a trace for people: a self-contained HTML page (:mod:`carve.report.html_view`)."""
