"""The `python -m infer` commands: argparse adapters only, each over one library function of infer."""
