"""Software in the loop: the simulated ship paced to the wall clock on NMEA 0183 and Signal K.

``nmea`` encodes the ship's state and decodes rudder orders and headings to steer (with
checksums), ``signalk`` builds delta messages and reads PUTs, ``transport`` owns the
sockets (UDP, TCP, HTTP; loopback unless told otherwise), ``session`` runs a scenario
live on the one engine, records what it receives and replays a record bit for bit.
``docs/live.md`` says how to connect a chart plotter or an autopilot.
"""

__all__: list[str] = []
