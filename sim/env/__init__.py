"""Any scenario as a PettingZoo multi-agent environment (docs/env.md).

``sim.env.parallel_env(scenario)`` returns a ``pettingzoo.ParallelEnv`` whose agents are the
scenario's robots, stepped by :class:`sim.Simulation`. It needs the optional extra ``env``
(``pip install 'rectform[env]'``, which brings pettingzoo and gymnasium).
"""

from __future__ import annotations

try:
    import gymnasium  # noqa: F401
    import pettingzoo  # noqa: F401
except ImportError as exc:  # tests/sim/env hide pettingzoo to see this message
    raise ImportError(f"sim.env needs the optional extra 'env' ({exc.name} is missing): "
                      "pip install 'rectform[env]'") from exc

from sim.env.actions import Command, acceleration
from sim.env.adapters import ControllerPolicy, LocalPaperPolicy
from sim.env.observations import Layout
from sim.env.parallel import TERMINATE_ON, RectformEnv, parallel_env
from sim.env.rewards import Progress, Reward, Transition

__all__ = ["TERMINATE_ON", "Command", "ControllerPolicy", "Layout", "LocalPaperPolicy",
           "Progress", "RectformEnv", "Reward", "Transition", "acceleration", "parallel_env"]
