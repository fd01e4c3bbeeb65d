"""Results without Django: the statistics, screening, plots, the report, exports and simulated
participants. An import-linter contract keeps Django out, so the analysis runs on exported
ratings anywhere, with no database."""
