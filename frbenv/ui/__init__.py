"""``frb ui``: a local web interface (Dash) over the design, the linear screen, run-ups, the
nonlinear tools and the evaluation store. Needs the ``[ui]`` extra; serves on 127.0.0.1 by
default. Nothing here is imported by the layers below; `frbenv.ui.cli` registers the
subcommand without importing Dash (docs/ui.md)."""
