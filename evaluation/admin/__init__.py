"""The researcher's admin: experiments and their pages (clip uploads, clip tasks).

Django's admin autodiscovery imports this package; importing :mod:`experiments` registers
every model's admin.
"""

from evaluation.admin import experiments  # noqa: F401 (registers the admin pages)
