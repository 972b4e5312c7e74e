"""The simulation core: component protocols, the one engine, results and metrics.

``protocols`` declares what a plant, steering gear, controller, sensor, estimator,
disturbance and reference are; ``conformance`` checks a component against them.
``engine.simulate_batch`` is the one entry point; it runs ``fastengine`` (compiled) or its
own numpy loop (your own components; the test oracle).  ``runner`` builds batches from a
scenario, ``results`` holds what comes back, ``metrics`` scores it, ``seeding`` derives
every random generator, ``jitcache`` keys the compiled kernels on their source.
"""

__all__: list[str] = []
