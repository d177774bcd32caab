"""The ``cosim linearize`` and ``cosim margins`` commands."""

from __future__ import annotations

import json
import math
import shutil

import pytest

from cosim.cli import main

pytestmark = pytest.mark.skipif(shutil.which("gcc") is None, reason="the C test FMUs need gcc")

LOOP = """
    experiment: {{stop: 2.0, step: {h}}}
    components:
      plant: {{fmu: lag.fmu}}
      ctrl:  {{fmu: gain.fmu, parameters: {{k: -30.0}}}}
    connections: [plant.y -> ctrl.u, ctrl.y -> plant.u]
"""


@pytest.fixture
def loop(cfmu, scenario):
    cfmu("Lag", as_="lag.fmu")
    cfmu("Gain", as_="gain.fmu")
    return lambda h: scenario(LOOP.format(h=h), f"loop_{h}.yaml")


def test_linearize_reports_a_step_rate_instability(loop, tmp_path, capsys):
    out = tmp_path / "lin"
    assert main(["linearize", str(loop(0.1)), "--at", "0.5", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    z = math.exp(-0.1) - 30 * (1 - math.exp(-0.1))
    assert "verdict: unstable (max |z| = 1.95004" in text
    assert "poles s (1/s): -31" in text and "verdict: stable (max Re(s) = -31" in text
    data = json.loads((out / "linear.json").read_text())
    assert data["scheduled"]["verdict"]["status"] == "unstable"
    assert data["scheduled"]["verdict"]["spectral_radius"] == pytest.approx(abs(z), rel=1e-6)
    assert data["continuous"]["verdict"]["status"] == "stable"
    assert data["components"]["plant"]["method"] == "identified"
    assert data["components"]["ctrl"]["step_map"]["D"] == [[-30.0]]
    # the fastest mode over the 1.5 s left of the run: |z|^15 steps, sign-alternating (5 Hz at 0.1 s)
    assert f"grows x{abs(z) ** 15:.3g} over the 1.5 s left of the run" in text
    assert data["scheduled"]["growth_over_remaining"] == pytest.approx(abs(z) ** 15, rel=1e-6)


def test_marginal_rate_relabels_slow_growth_and_is_checked(loop, tmp_path, capsys):
    z = math.exp(-0.1) - 30 * (1 - math.exp(-0.1))
    rate = math.log(abs(z)) / 0.1
    assert main(["linearize", str(loop(0.1)), "--at", "0.5", "--out", str(tmp_path / "a"),
                 "--marginal-rate", str(1.01 * rate)]) == 0
    assert "verdict: marginal (max |z| = 1.95004" in capsys.readouterr().out
    assert main(["linearize", str(loop(0.1)), "--at", "0.5", "--out", str(tmp_path / "b"),
                 "--marginal-rate", "-1"]) == 2
    err = capsys.readouterr().err
    assert "marginal rate must be a finite rate >= 0" in err and "Traceback" not in err


def test_margins_writes_json_plots_and_a_table(loop, tmp_path, capsys):
    out = tmp_path / "m"
    argv = ["margins", str(loop(0.01)), "--at", "0.5", "--break", "plant.y -> ctrl.u", "--out", str(out)]
    assert main(argv) == 0
    text = capsys.readouterr().out
    assert "plant.y -> ctrl.u  scheduled 10 ms" in text and "continuous" in text
    data = json.loads((out / "margins.json").read_text())
    (s,) = data["scheduled"]
    h = 0.01
    assert s["gain_margin"] == pytest.approx((1 + math.exp(-h)) / (30 * (1 - math.exp(-h))), rel=1e-6)
    assert s["phase_crossover"] == pytest.approx(math.pi / h, rel=1e-9)
    assert s["closed_loop"] == "stable"
    assert data["continuous"][0]["gain_margin"] is None  # inf: a first-order loop has no phase crossover
    for name in ("bode.png", "nyquist.png", "disk_margin.png"):
        assert (out / name).stat().st_size > 10_000


def test_margins_unknown_break_exits_2_naming_it(loop, tmp_path, capsys):
    argv = ["margins", str(loop(0.1)), "--at", "0.5", "--break", "plant.y -> ctrl.u",
            "--break", "plant.x -> ctrl.k", "--out", str(tmp_path / "m")]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert "'plant.x -> ctrl.k' is not a connection of the scenario" in err[0]
    assert not (tmp_path / "m").exists()  # nothing ran


def test_operating_point_off_grid_exits_2(loop, capsys):
    assert main(["linearize", str(loop(0.1)), "--at", "0.55"]) == 2
    assert "not a point of the base grid" in capsys.readouterr().err


def test_steps_can_be_changed_from_the_command_line(loop, tmp_path, capsys):
    """The loop that is stable at 0.01 s, linearised with the controller at 0.1 s: unstable."""
    path = str(loop(0.01))
    assert main(["linearize", path, "--at", "0.5", "--step", "ctrl=0.1", "--out", str(tmp_path), "-q"]) == 0
    data = json.loads((tmp_path / "linear.json").read_text())
    assert data["period_steps"] == 10 and data["scheduled"]["verdict"]["status"] == "unstable"
    assert main(["linearize", path, "--at", "0.5", "--step", "ctrl=0.015"]) == 2
    assert "not a whole multiple of the base step" in capsys.readouterr().err
    assert main(["linearize", path, "--at", "0.5", "--base-step", "0.1", "--out", str(tmp_path), "-q"]) == 0
    assert json.loads((tmp_path / "linear.json").read_text())["scheduled"]["verdict"]["status"] == "unstable"
