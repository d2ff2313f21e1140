"""CLI command modules. Each module defines ``register(app)`` and is discovered by :mod:`rungait.cli`.

One module per area, so that the commands stay next to nothing but their own imports; the heavy work is
imported inside each command function.
"""
