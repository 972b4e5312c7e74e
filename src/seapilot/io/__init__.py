"""Files in and out: scenario TOML (``scenario``, ``scenariodoc``), result files
(``outputs``, ``runfiles``), figures (``plotting``) and the HTML report (``report``)."""

__all__: list[str] = []
