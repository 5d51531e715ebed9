"""interfacelab: interfacial fluctuation spectra of two-population cell sheets.

The package is a library with a thin command-line layer on top (``interfacelab.cli``).
Importing it is cheap: the subpackages (``io``, ``models``, ``extract``, ``analysis``)
are imported on demand, so numba and OpenCV load only when a command needs them.
"""

from interfacelab._version import __version__
from interfacelab.errors import InputError, InterfacelabError

__all__ = ["__version__", "InputError", "InterfacelabError"]
