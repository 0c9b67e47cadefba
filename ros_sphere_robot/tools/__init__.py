"""Command-line tools: the main-job runner, offline runs, reports and tables."""
