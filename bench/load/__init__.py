"""``python -m bench.load``: simulated participants through the whole survey, against gunicorn.

The client is asyncio with aiohttp (pinned in requirements.txt), not locust. A participant here
is one finite journey (consent, instructions, nine pages, the end) whose every step depends on
what the server sent, followed by an exact check of the database against what each client was
told; locust is built for open-ended loops of independent tasks, runs on gevent (whose monkey
patching would have to be kept away from the bench's Django and psycopg steps), and its
statistics would be re-counted here anyway. One asyncio process holds a hundred waiting
participants at almost no CPU, which matters when the load generator shares the server's two
cores; aiohttp is the asyncio client that holds up at that concurrency (httpx's pool is
markedly slower under many concurrent connections).

See docs/load.md for the method and what the figures mean; ``python -m bench.load --help``.
"""
