"""MuJoCo's warnings into :mod:`logging`, never into ``MUJOCO_LOG.TXT`` in the user's working directory.

MuJoCo's default handler prints a warning on stderr and appends it to
``MUJOCO_LOG.TXT`` in the current directory. Inside a batch of simulations the
engine is silenced and every warning becomes that individual's failure cause
(``MjcfPidProblem._quiet_engine``, ``MjcfPolicyProblem._quiet_engine``); anywhere else -- a deploy medium's
``mj_step``, the replay video's ``mj_forward``, the viewer -- a warning goes to
the ``mujoco`` logger instead: the console and the run's ``run.log``. Installed
when a problem is built (or unpickled in a worker) and kept for the process.
MuJoCo's errors already reach Python as exceptions (``mujoco.FatalError``).
"""

from __future__ import annotations

import logging

import mujoco

log = logging.getLogger("mujoco")


def _to_logging(message: str) -> None:
    log.warning("%s", str(message).strip())


def route_engine_warnings() -> None:
    """Send MuJoCo's warnings to the ``mujoco`` logger for the rest of the process (idempotent)."""
    if mujoco.get_mju_user_warning() is not _to_logging:
        mujoco.set_mju_user_warning(_to_logging)
