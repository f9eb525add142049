"""Study files: one TOML loader turning a study into a tree of frozen dataclasses.

A study says which model to run (``[study] model``), which of its parameters
vary (``[[factors]]``) and over which design (``[design]``), which stay fixed
(``[model]``, ``[trajectory]``), what is measured (``[[responses]]``), what to
do with the results (``[analysis]``) and where to run (``[execution]``). Every
key is documented in ``docs/study_files.md`` and ``studies/annotated_example.toml``.
The ``[design]`` table is handed to the plug-in its ``type`` names
(:mod:`doe.designs`), which validates its own options.

:func:`load_study` (:mod:`doe.study.loader`) is the only way in. It rejects unknown keys, wrong types,
missing required keys and values outside what the model allows, raising
:class:`~doe.errors.StudyError` whose one-line message names the file, the key
path, what was found and what is allowed. It writes nothing anywhere.

The dataclasses and the hash are in :mod:`doe.study.schema`, the readers of
the tables in :mod:`doe.study.tables` and :mod:`doe.study.refine_table`.
"""

from doe.study.loader import StudyWarning, load_study
from doe.study.refine_table import DEFAULT_REFINE_KIND, MAX_GP_TRAINING
from doe.study.schema import (CODED_SUFFIX, DEFAULT_MAX_RUNS, HASH_VERSION, LIMIT_SIDES, MODEL_ORDERS,
                              RESERVED_COLUMNS, Analysis, Execution, Factor, Refine, ReportOptions, Study)

__all__ = ["Analysis", "CODED_SUFFIX", "DEFAULT_MAX_RUNS", "DEFAULT_REFINE_KIND", "Execution", "Factor",
           "HASH_VERSION", "LIMIT_SIDES", "MAX_GP_TRAINING", "MODEL_ORDERS", "RESERVED_COLUMNS", "Refine",
           "ReportOptions", "Study", "StudyWarning", "load_study"]
