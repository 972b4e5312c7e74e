"""``--policy MODULE:NAME``: a policy from a Python module as a controller (``seapilot run``,
``seapilot verdict``)."""

from __future__ import annotations

import importlib
import sys

from ..control.policy import ObservationSpec, PolicyController
from ..errors import ConfigError

__all__ = ["POLICY_HELP", "policy_controller"]

POLICY_HELP = ("also judge a policy (a callable from observation to action, or a model with "
               "predict; see docs/learning.md) on the same seeds; MODULE is imported from the "
               "current folder or the Python path")


def policy_controller(spec_text: str, scenario):
    """``--policy MODULE:NAME`` as a :class:`~seapilot.control.policy.PolicyController`.

    ``NAME`` (a callable from observation to action, or a model with ``predict``) is
    imported from ``MODULE`` (the current folder first, then the Python path) and wrapped
    with the observation and action of the scenario's steering machine; the controller's
    name is ``NAME``.
    """
    module_name, _, attr = spec_text.partition(":")
    if not module_name or not attr:
        raise ConfigError("--policy", f"must be MODULE:NAME, got {spec_text!r}")
    if "" not in sys.path and "." not in sys.path:
        sys.path.insert(0, "")  # a module in the current folder, as python -m does
    try:
        module = importlib.import_module(module_name)
    except ImportError as exc:
        raise ConfigError("--policy", f"cannot import {module_name!r}: {exc}") from None
    policy = getattr(module, attr, None)
    if policy is None or not (callable(policy) or hasattr(policy, "predict")):
        raise ConfigError("--policy", f"{module_name}.{attr} must be a callable or have "
                                      f"predict, got {type(policy).__name__}")
    if attr in scenario.controllers:
        raise ConfigError("--policy", f"name {attr!r} is one of the scenario's controllers")
    return PolicyController(policy, ObservationSpec.for_steering(scenario.steering_machine()),
                            name=attr)
