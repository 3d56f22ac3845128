"""gridpilot service layer."""
