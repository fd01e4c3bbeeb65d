"""The staff's results pages and downloads: the report with its plots, and the ratings exports."""
