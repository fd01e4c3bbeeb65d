"""python -m scripts.calibrate_procedural: the grid of gains -> spread and speed that chose
procedural.GAINS (PROCEDURAL DATA)."""

import re
from dataclasses import replace

import pytest

from scripts import calibrate_procedural as calibrate
from synthesis.corpus import procedural


@pytest.fixture(scope="module")
def spoken():
    return calibrate.spoken_utterances(26)  # two per speaker


def test_the_gains_move_the_figures_the_way_they_are_meant_to(spoken):
    still = replace(procedural.GAINS, sway_deg=0.0, speech=1.0, gesture=1.0)
    figures = calibrate.measure_gains(spoken, still)
    swaying = calibrate.measure_gains(spoken, replace(still, sway_deg=5.0))
    gesturing = calibrate.measure_gains(spoken, replace(still, gesture=2.0))
    assert swaying["spread_deg"] > figures["spread_deg"] + 2
    assert gesturing["speed_deg_per_s"] > figures["speed_deg_per_s"]
    assert calibrate.measure_gains(spoken, still) == figures, "the same rows every run"


def test_it_prints_one_row_per_combination_and_marks_the_corpus_gains(capsys):
    gains = procedural.GAINS
    argv = ["--n", "2", "--sway", "0", str(gains.sway_deg), "--speech", str(gains.speech)]
    assert calibrate.main([*argv, "--gesture", str(gains.gesture)]) == 0
    out = capsys.readouterr().out
    assert out.startswith("PROCEDURAL DATA")
    rows = [line for line in out.splitlines() if re.match(r"\s+\d+\.\d\d\s", line)]
    assert len(rows) == 2 and "(procedural.GAINS)" in rows[1]


def test_the_corpus_gains_put_its_first_utterances_in_peoples_range(spoken):
    figures = calibrate.measure_gains(spoken, procedural.GAINS)
    assert calibrate.in_target(figures), figures
