"""The `python -m datagen` commands: argparse adapters only, each `add_arguments(parser)` and
`run(args) -> int` over one library function (heavy imports inside `run`, so `--help` stays fast)."""
