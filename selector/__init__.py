"""gridpilot selector layer."""
