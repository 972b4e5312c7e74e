"""The ship library: manoeuvring models of merchant ships, each one kernel and one plant.

``mariner`` (the Mariner-class cargo ship, Chislett & Strom-Tejsen 1965), ``container``
(the Son & Nomoto 1982 container ship, 4-DOF with roll and shaft speed) and ``tanker``
(the Esso Bernicia 190,000 dwt tanker of Van Berlekom & Goddard 1972, with water depth)
each write their equations once, as a numba-compilable kernel
``<ship>_derivative(x, delta, tau, p, out)``; ``plant`` wraps a kernel as a
:class:`~seapilot.protocols.Plant`; ``mss`` gives the same kernels MSS's signatures,
state order and units; ``design`` derives the autopilot design model (Nomoto K, T and the
eq. (6) coefficients) from a plant's linearisation; ``library`` is the registry
``seapilot ships`` lists and ``[vessel] model`` selects from.  A plant layer: it may use
``sea`` and ``models``, never the controllers or the engine.
"""

__all__: list[str] = []
