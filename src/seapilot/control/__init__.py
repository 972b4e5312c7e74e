"""What the autopilot sees and does.

``controllers`` (SMC, ASMC, SMC+NDO, open loop, zig-zag), ``baselines`` (PID and LQR),
``reference`` (course-change reference models) and ``sensors`` (measurement errors and
the wave filter).
"""

__all__: list[str] = []
