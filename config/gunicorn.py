"""gunicorn's settings that every way of serving the app shares (``make demo``, the load bench, a
deployment): ``python -m gunicorn -c config/gunicorn.py config.wsgi:application --bind ...``.
Workers and threads stay on the command line: they follow the machine's cores."""

# Seconds an idle keep-alive connection stays open. A phrase page is quiet for a clip's length
# (the study's clips are 5 to 9 s) and more while the participant thinks, then reuses its
# connection for the next report. gunicorn's default of 2 s closes it in that gap, and a reuse
# that races the close is cut: 5 of 100 scripted participants at honest pacing had a request cut
# that way. 75 s outlasts any quiet gap within a page, and is nginx's default keepalive_timeout;
# a proxy in front must close its idle upstream connections sooner than this.
keepalive = 75

# The thread worker: idle keep-alive connections wait in its poller, not in a thread.
worker_class = "gthread"
