"""hobm-doe: study files, designs, campaigns and the ``doe`` command line.

``doe`` is the top layer: it uses ``sim_backend`` and ``surrogate``, and neither
of them imports it. Kept import-light on purpose: the CLI's start-up time is
part of every command.
"""

from surrogate._version import __version__

__all__ = ["__version__"]
