"""Plumbing a newcomer may skip: compiled queries, the rate-limit counters and limits, byte
ranges of stored media, error views, the request log and request checks, and the session store."""
