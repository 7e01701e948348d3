"""The Ray session: token authentication, kept on for every run of the package, and the connection.

A Ray node listens on every interface of its machine, the local Ray of `make run` too: the GCS,
the raylet, the object manager, every worker and the dashboard agent (12 listeners not on loopback
were counted on a local Ray of 2 CPUs). Anyone who reaches those ports can run code there, so the package
never runs Ray without token authentication: `secure()` sets RAY_AUTH_MODE=token unless the caller
chose a mode, whatever the installed Ray's default is. A local Ray then makes its token once, in
~/.ray/auth_token; a client of a cluster needs that cluster's token, in ~/.ray/auth_token, in the
file RAY_AUTH_TOKEN_PATH names, or in RAY_AUTH_TOKEN (README, "Ray and its token").

Ray reads RAY_AUTH_MODE when it is first imported, so `secure()` must run before `import ray`:
the command line calls it first thing, and `connect` again for library callers.
"""
from __future__ import annotations

import logging
import os
import sys

MODE = "RAY_AUTH_MODE"


def secure() -> str:
    """Turn token auth on unless RAY_AUTH_MODE is set already; return the mode in force. Warn if
    ray was imported before (its mode is then whatever it read at import)."""
    if MODE not in os.environ and "ray" in sys.modules:
        print("warning: ray was imported before the package set RAY_AUTH_MODE=token: set it yourself "
              "before importing ray", file=sys.stderr)
    return os.environ.setdefault(MODE, "token")


def connect(address: str | None) -> bool:
    """Join the cluster at address (or RAY_ADDRESS), else start a local Ray on this machine's cores.
    Returns True if this call started or joined Ray (and should shut it down)."""
    secure()
    import ray
    if ray.is_initialized():
        return False
    address = address or os.environ.get("RAY_ADDRESS")
    if address:
        ray.init(address=address, logging_level=logging.WARNING)
    else:
        ray.init(address="local", num_cpus=os.cpu_count(), include_dashboard=False, logging_level=logging.WARNING)
    return True
