"""Use cases, one module per command.

Each function takes typed values (paths, numbers, tuples, slices; never command-line
strings), checks its outputs before any work, writes them atomically and returns the
dictionary its command prints with ``--json``.  The command line (:mod:`interfacelab.cli`)
and the public API (:mod:`interfacelab.api`) are thin layers over these; the sweep
runner (:mod:`interfacelab.sweep.runner`) runs the chain once per run of its grid.

==========================  ==============================================
module                      commands
==========================  ==============================================
:mod:`.simulate`            ``simulate bridge``, ``simulate voronoi``, ``simulate vertex``
:mod:`.streaming`           (the streamed runs of ``simulate voronoi/vertex``)
:mod:`.extract`             ``extract``
:mod:`.spectrum`            ``spectrum``
:mod:`.fit`                 ``fit cwt``, ``fit bridge``, ``fit xi``, ``fit sharpening``
:mod:`.files`               ``export``, ``info``
:mod:`.chain`               the chain simulate -> extract -> spectrum -> fit, written once
:mod:`.pipeline`            ``pipeline`` (the chain on a small default)
==========================  ==============================================
"""
