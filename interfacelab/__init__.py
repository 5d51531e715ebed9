"""interfacelab: interfacial fluctuation spectra of two-population cell sheets.

The package is a library with a thin command-line layer on top (``interfacelab.cli``)
and a public Python API, one function per command (docs/api.md):

==========================  ==============================================
function                    command
==========================  ==============================================
:func:`read`                (any file, as the typed object the next step takes)
:func:`simulate_voronoi`    ``simulate voronoi``
:func:`simulate_vertex`     ``simulate vertex``
:func:`simulate_bridge`     ``simulate bridge``
:func:`extract`             ``extract``
:func:`spectrum`            ``spectrum``
:func:`fit_cwt`             ``fit cwt``
:func:`fit_bridge`          ``fit bridge``
:func:`fit_xi`              ``fit xi``
:func:`fit_sharpening`      ``fit sharpening``
:func:`export`              ``export``
==========================  ==============================================

Example
-------
>>> import interfacelab as il                                      # doctest: +SKIP
>>> fit = il.fit_cwt(il.spectrum(il.extract("samples/points.csv", period=48, units="cell")))
>>> fit.kt_over_gamma_eff, fit.kt_over_gamma_eff_ci                # doctest: +SKIP

Importing the package is cheap: the API (and numpy, numba, h5py with it) is imported on
first use of one of its functions, the subpackages (``io``, ``models``, ``extract``,
``analysis``) when a command or a function needs them.
"""

import types as _types

import interfacelab.extract as _extract_package
from interfacelab._version import __version__
from interfacelab.errors import InputError, InterfacelabError

#: The functions of :mod:`interfacelab.api`, imported on first use.
_API = (
    "read",
    "simulate_voronoi",
    "simulate_vertex",
    "simulate_bridge",
    "spectrum",
    "fit_cwt",
    "fit_bridge",
    "fit_xi",
    "fit_sharpening",
    "export",
)

__all__ = ["__version__", "InputError", "InterfacelabError", "extract", *_API]


def __getattr__(name: str):
    if name in _API:
        from interfacelab import api

        value = getattr(api, name)
        globals()[name] = value  # found directly from now on
        return value
    raise AttributeError(f"module 'interfacelab' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})


class _CallableSubpackage(_types.ModuleType):
    """The subpackage ``interfacelab.extract`` (tracing code) is also the API's step
    ``interfacelab.extract(...)``: one name cannot hold both a module and a function, so
    calling the module calls :func:`interfacelab.api.extract`."""

    def __call__(self, *args, **kwargs):
        """``interfacelab.extract(input, output=None, **options)``: see
        :func:`interfacelab.api.extract` (``help(interfacelab.api.extract)``)."""
        from interfacelab.api import extract as run_extract

        return run_extract(*args, **kwargs)


_extract_package.__class__ = _CallableSubpackage
extract = _extract_package
