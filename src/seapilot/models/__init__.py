"""Plants and actuators: what the ship and its steering machine do.

``vessel`` (the 1-DOF feedback-linearised yaw model of the paper), ``fourdof`` (the
4-DOF surge-sway-roll-yaw model of the same vessel) and ``steering`` (the steering machine:
angle, rate and dead-band limits).  Nothing here knows about waves or controllers.
"""

__all__: list[str] = []
