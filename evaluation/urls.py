"""The app's URLs: the participant's survey and the staff's results pages."""

from django.urls import path

from evaluation.results import views as results
from evaluation.survey import views as survey

app_name = "evaluation"
urlpatterns = [
    path("", survey.home, name="home"),
    path("s/<str:code>/", survey.entry, name="entry"),
    path("p/<str:code>/", survey.participant_home, name="participant"),
    path("p/<str:code>/start/", survey.start, name="start"),
    path("p/<str:code>/page/<int:position>/", survey.submit_page, name="submit_page"),
    path(
        "p/<str:code>/page/<int:position>/clips/<str:letter>/",
        survey.clip_event,
        name="clip_event",
    ),
    path("p/<str:code>/page/<int:position>/answer/", survey.page_answer, name="page_answer"),
    path("m/<str:token>.<str:kind>", survey.stimulus_media, name="media"),
    path("staff/experiments/<slug:slug>/report/", results.report, name="report"),
    path("staff/experiments/<slug:slug>/report.html", results.report_file, name="report_file"),
    path("staff/experiments/<slug:slug>/ratings.<str:fmt>", results.export, name="export"),
]
