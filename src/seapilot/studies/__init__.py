"""Studies built on the engine: the paper's reproduction, campaigns, course changing,
manoeuvres and gain tuning.  Each turns a scenario into tables and figures."""

__all__: list[str] = []
