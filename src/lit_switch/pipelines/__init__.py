"""What the CLI and the Makefile call: generate, stats, expert eval, pretrain."""
