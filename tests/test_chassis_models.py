"""Which chassis model a port's URL names has one answer, and every floor that asks gets it:
the capture header, verify and the drive panel say the model the simulator behind the port
runs, and one list of models serves them all."""
from __future__ import annotations

import argparse

import pytest

from assistant.capture.recorder import model_of
from assistant.chassis_models import CHASSIS_MODELS, model_from_url
from assistant.sim.config import MODELS as SIM_MODELS
from assistant.sim.url import parse_sim_url
from assistant.verify.cli import _model_and_scale
from assistant.verify.runner import MODELS as VERIFY_MODELS

URLS = ["sim://mec?rate=50", "sim://", "SIM://Akm", "sim:///omni", "sim://akm#top",
        "sim://4wd?timescale=2", "sim://tank", "sim://mec/akm", "sim://[mec", "/dev/ttyUSB0",
        "COM7", "socket://localhost:7000", "replay:///tmp/run.wtcap", "loop://"]


def simulated(url: str) -> str | None:
    """The model the simulator runs for ``url``, None when it opens no simulator."""
    if not url.lower().startswith("sim://"):
        return None
    try:
        return parse_sim_url(url).model
    except ValueError:
        return None


@pytest.mark.parametrize("url", URLS)
def test_the_url_names_the_model_the_simulator_runs(url):
    assert model_from_url(url) == simulated(url)


@pytest.mark.parametrize("url", URLS)
def test_the_capture_header_and_verify_take_the_same_answer(url):
    model = simulated(url)
    assert model_of(url) == (f"sim {model}" if model else None)
    if model is not None:  # verify refuses a sim:// URL the simulator refuses (exit 2)
        args = argparse.Namespace(port=url, model=None)
        assert _model_and_scale(args)[:2] == (model, "url")


def test_one_list_of_models_for_every_floor():
    assert SIM_MODELS == VERIFY_MODELS == CHASSIS_MODELS
