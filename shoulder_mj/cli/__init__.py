"""The ``shoulder-mj`` command line: one module per command group, thin over the API; the
last stage, may import all the others; nothing imports it."""
