"""The command convention of every package here (datagen, train, infer, oceanloc): `prog COMMAND ...`,
each command a module of a `commands/` folder with `add_arguments(parser)` and `run(args) -> int`,
and the flags several commands share. Command modules keep their top-level imports light (heavy
ones inside `run`), so `--help` stays fast."""
from __future__ import annotations

import argparse

from datagen.common.errors import ConfigError, exit_status
from datagen.common.ray_session import secure

#: the model band of the paper (Hz): frequencies outside it are refused unless --band widens it
BAND_HZ = (100.0, 200.0)


def add_band(p):
    p.add_argument("--band", nargs=2, type=float, default=BAND_HZ, metavar=("LO", "HI"),
                   help="allowed frequency band in Hz (default: the paper's 100 200)")


def add_env(p, required: bool = True, what: str = "environment", bty: bool = True):
    """--env and, where a range-dependent environment is allowed (`bty`), --bty
    (datagen.physics.track.load_environment reads them)."""
    p.add_argument("--env", required=required, help=f"{what}: an environment YAML, a track YAML (nodes or a "
                   "bathymetry: range-dependent), or a KRAKEN .env (see README)")
    if bty:
        p.add_argument("--bty", default=None, help="an Acoustics Toolbox .bty bathymetry along the track, applied to --env")


def check_band(field: str, freqs_hz, band):
    lo, hi = band
    for f in freqs_hz:
        if not lo <= f <= hi:
            raise ConfigError(field, float(f), f"[{lo:g}, {hi:g}] Hz (the band; widen it with --band)")


def run_commands(prog: str, description: str, commands: dict, argv=None) -> int:
    """Parse argv and run its command. commands: name -> (command module, one-line help), each module
    with add_arguments(parser) and run(args) -> int; bad input prints one line and exits 2, bad data 1."""
    parser = argparse.ArgumentParser(prog=prog, description=description)
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name, (module, help_) in commands.items():
        p = sub.add_parser(name, help=help_, description=help_)
        p.set_defaults(_module=module)
        module.add_arguments(p)
    args = parser.parse_args(argv)
    secure()  # before any command imports ray
    return exit_status(lambda: args._module.run(args))
