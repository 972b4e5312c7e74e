"""The environment: irregular waves and the loads they put on the hull.

``waves`` (spectra, seeded wave realisations, RAO tables and the yaw moment / 4-DOF
force rows at the encounter frequency) and ``froudekrylov`` (closed-form Froude-Krylov
loads of a box hull).
"""

__all__: list[str] = []
