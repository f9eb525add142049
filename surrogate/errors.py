"""Errors of :mod:`surrogate`, which imports nothing from ``doe``.

The ``doe`` CLI turns a :class:`SurrogateError` into its one-line error with
exit code 2.
"""

from __future__ import annotations


class SurrogateError(Exception):
    """A surrogate cannot be fitted, loaded or evaluated as asked."""
