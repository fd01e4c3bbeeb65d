"""The project's URLs: the admin at /admin/, the evaluation app everywhere else."""

from django.contrib import admin
from django.urls import include, path

urlpatterns = [
    path("admin/", admin.site.urls),
    path("", include("evaluation.urls")),
]

# Error pages that never read the request body (see evaluation.lib.errors).
handler400 = "evaluation.lib.errors.bad_request"
handler403 = "evaluation.lib.errors.permission_denied"
handler404 = "evaluation.lib.errors.page_not_found"
handler500 = "evaluation.lib.errors.server_error"
