"""The `python -m oceanloc` commands: argparse adapters over oceanloc.job."""
