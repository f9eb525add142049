"""hobm-doe: study files, designs, campaigns and the ``doe`` command line.

``doe`` is the top layer: it uses ``sim_backend`` and ``surrogate``, and neither
of them imports it. Kept import-light on purpose: the CLI's start-up time is
part of every command.
"""

from importlib.metadata import PackageNotFoundError, version

# the one source is pyproject.toml, read from the installed distribution (as
# surrogate._version does; importing surrogate here would cost the CLI ~1 s)
try:
    __version__: str = version("hobm-doe")
except PackageNotFoundError:  # a source tree that was never installed
    __version__ = "0+unknown"

__all__ = ["__version__"]
