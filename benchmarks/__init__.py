"""gridpilot benchmarks layer."""
