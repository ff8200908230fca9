"""One module per ``robopool`` subcommand (see services/cli.py)."""
