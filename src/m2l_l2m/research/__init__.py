"""Research diagnostics: one question each, run as ``python -m m2l_l2m.research.NAME``.

They sit above the library (nothing in ``data``, ``models``, ``decoding``, ``metrics``,
``evaluation``, ``lit``, ``analysis``, ``demo`` or ``cli`` imports them) and share one run loader and
one argument parser (:mod:`m2l_l2m.research.runs`). docs/usage.md, "Research diagnostics", says
which question each answers."""
