"""`python -m oceanloc COMMAND`: the main job, in the command convention of datagen and train."""
from __future__ import annotations

from datagen.common.cli import run_commands
from oceanloc.commands import run

COMMANDS = {
    "run": (run, "the whole chain on a grid: generate and verify its dataset on Ray, train, calibrate, evaluate"),
}


def main(argv=None) -> int:
    return run_commands("python -m oceanloc", "Deep-learning source localization from one hydrophone (Niu et al., "
                        "JASA 2019): the main job.", COMMANDS, argv)
