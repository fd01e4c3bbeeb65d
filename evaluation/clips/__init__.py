"""The researcher's clip pipeline: every way clips reach an experiment (uploads, ZIPs, manifests,
clips made from text or motion by background tasks, attention checks) and the checks a phrase's
clips pass before participants see them."""
