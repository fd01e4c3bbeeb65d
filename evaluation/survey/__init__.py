"""The participant's survey: its views and forms, who a participant is, the viewing rule and the
order pages and clips are shown in. Nothing here imports the admin (an import-linter contract)."""
