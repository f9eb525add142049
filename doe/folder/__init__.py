"""A results folder: atomic writes (:mod:`~doe.folder.atomic`), taking a folder to write into
(:mod:`~doe.folder.claim`), content keys (:mod:`~doe.folder.keys`), the manifest of derived
files (:mod:`~doe.folder.manifest`) and the crash-safe store of runs (:mod:`~doe.folder.store`).

Importing this package imports none of its modules.
"""
