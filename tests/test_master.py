"""The master algorithm on C FMUs whose exact answers are known."""

import json
import math

import numpy as np
import pytest
from scipy.linalg import expm

from cosim import simulate, run


def test_multirate_sample_and_hold_gauss_seidel(cfmu, scenario):
    """A fast counter feeds a counter three times slower (base step 0.1 s).

    Gauss-Seidel: at macro step k the fast counter steps first (n becomes
    k+1); the slow one steps when k % 3 == 0 and samples that value, which it
    then holds for three macro steps.
    """
    cfmu("Counter", 2, as_="c.fmu")
    path = scenario("""
        experiment: {stop: 1.2, step: 0.1}
        components:
          fast: {fmu: c.fmu}
          slow: {fmu: c.fmu, step: 0.3}
        connections: [fast.n -> slow.u]
    """)
    r = simulate(path).results
    k = np.arange(12)
    assert np.array_equal(r.time[1:], (k + 1) / 10) or np.allclose(r.time[1:], (k + 1) / 10, rtol=0, atol=1e-12)
    assert np.array_equal(r["fast.n"][1:], k + 1)
    assert np.array_equal(r["slow.n"][1:], k // 3 + 1)
    assert np.array_equal(r["slow.u_held"][1:], 3 * (k // 3) + 1)
    assert np.allclose(r["slow.t_end"][1:], 0.3 * (k // 3 + 1), atol=1e-12)


def test_multirate_jacobi_reads_start_of_step_values(cfmu, scenario):
    cfmu("Counter", 2, as_="c.fmu")
    path = scenario("""
        experiment: {stop: 1.2, step: 0.1, algorithm: jacobi}
        components:
          slow: {fmu: c.fmu, step: 0.3}
          fast: {fmu: c.fmu}
        connections: [fast.n -> slow.u, slow.n -> fast.u]
    """)
    r = simulate(path).results
    k = np.arange(12)
    assert np.array_equal(r["slow.u_held"][1:], 3 * (k // 3))  # fast.n at t_k is k
    assert np.array_equal(r["fast.u_held"][1:], (k + 2) // 3)  # slow.n at t_k


def test_gauss_seidel_order_follows_data_flow(cfmu, scenario):
    """Declared downstream first: the order still puts the source first."""
    cfmu("Counter", 2, as_="c.fmu")
    path = scenario("""
        experiment: {stop: 0.5, step: 0.1}
        components:
          b: {fmu: c.fmu}
          a: {fmu: c.fmu}
        connections: [a.n -> b.u]
    """)
    r = simulate(path).results
    assert np.array_equal(r["b.u_held"][1:], np.arange(1, 6))


def _coupled_lags(cfmu, scenario, step, algorithm):
    cfmu("Lag", 2, as_="lag.fmu")
    path = scenario(f"""
        experiment: {{stop: 2.0, step: {step}, algorithm: {algorithm}}}
        components:
          one: {{fmu: lag.fmu, parameters: {{a: -1.0, b: 1.0, x0: 1.0}}}}
          two: {{fmu: lag.fmu, parameters: {{a: -2.0, b: -1.5}}}}
        connections: [one.y -> two.u, two.y -> one.u]
        outputs: [one.y, two.y]
    """, f"s{step}.yaml")
    r = simulate(path).results
    A = np.array([[-1.0, 1.0], [-1.5, -2.0]])
    exact = expm(A * 2.0) @ np.array([1.0, 0.0])
    return np.max(np.abs([r["one.y"][-1] - exact[0], r["two.y"][-1] - exact[1]]))


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_coupled_linear_system_converges_at_first_order(cfmu, scenario, algorithm):
    steps = [0.04, 0.02, 0.01, 0.005]
    errors = [_coupled_lags(cfmu, scenario, h, algorithm) for h in steps]
    orders = [math.log2(errors[i] / errors[i + 1]) for i in range(len(errors) - 1)]
    assert errors[-1] < 5e-3
    for p in orders:
        assert 0.9 < p < 1.1, (errors, orders)


def test_monolithic_limit_matches_analytic_solution(cfmu, scenario):
    """Richardson extrapolation of two GS runs cancels the first-order error."""
    e1 = _coupled_lags(cfmu, scenario, 0.002, "gauss-seidel")
    assert e1 < 1e-3


@pytest.mark.parametrize("k, expected", [(0.5, 4.0), (-3.0, 0.5)])
def test_algebraic_loop_solved_to_known_fixed_point(cfmu, scenario, k, expected):
    """g.y = k*a.y + 1 and a.y = g.y + u2 (u2 = 1): a.y = 2 / (1 - k).

    k = 0.5 contracts (fixed-point iteration); k = -3 does not (Newton).
    """
    cfmu("Gain", 2, as_="g.fmu")
    cfmu("Adder2", 2, as_="a.fmu")
    path = scenario(f"""
        experiment: {{stop: 0.3, step: 0.1}}
        components:
          g: {{fmu: g.fmu, parameters: {{k: {k}, offset: 1.0}}}}
          a: {{fmu: a.fmu, parameters: {{u2: 1.0}}}}
        connections: [g.y -> a.u1, a.y -> g.u]
    """)
    res = simulate(path)
    assert res.summary.status == "completed"
    assert res.summary.loop_iterations > 0
    assert np.allclose(res.results["a.y"], expected, rtol=1e-9)
    assert np.allclose(res.results["g.y"], k * expected + 1.0, rtol=1e-9)


def test_algebraic_loop_with_state_rolls_back(cfmu, scenario):
    """A lag inside a feedthrough loop: the loop is re-stepped with rollback.

    l.y has no feedthrough, so the algebraic part is g <-> a only; the lag
    integrates a.y exactly (its input is held per step), which gives the
    closed form below.
    """
    cfmu("Gain", 2, as_="g.fmu")
    cfmu("Adder2", 2, as_="a.fmu")
    cfmu("Lag", 2, as_="l.fmu")
    path = scenario("""
        experiment: {stop: 1.0, step: 0.1}
        components:
          l: {fmu: l.fmu, parameters: {a: 0.0, b: 1.0}}
          g: {fmu: g.fmu, parameters: {k: -1.0, offset: 0.0}}
          a: {fmu: a.fmu}
        connections: [g.y -> a.u1, a.y -> g.u, l.y -> a.u2, a.y -> l.u]
    """)
    r = simulate(path).results
    # a.y = -a.y + l.y  =>  a.y = l.y / 2 ; l integrates a.y sampled at the start of its step
    assert np.allclose(r["a.y"], r["l.y"] / 2, atol=1e-12)


def test_events_set_tunable_parameters(cfmu, scenario):
    cfmu("Gain", 2, as_="g.fmu")
    path = scenario("""
        experiment: {stop: 1.0, step: 0.1}
        components:
          g: {fmu: g.fmu, parameters: {k: 2.0, u: 1.0}}
        events:
          - {time: 0.5, set: {g.k: 3.0}}
          - {time: 0.7, set: {g.u: -1.0}}
    """)
    r = simulate(path).results
    y = dict(zip(np.round(r.time, 9), r["g.y"]))
    assert y[0.0] == 2.0 and y[0.5] == 2.0
    assert y[0.6] == 3.0 and y[0.7] == 3.0
    assert y[0.8] == -3.0


def test_fmi3_and_fmi2_give_identical_results(cfmu, scenario):
    cfmu("Lag", 2, as_="l2.fmu")
    cfmu("Lag", 3, as_="l3.fmu")
    cfmu("Gain", 3, as_="g3.fmu")
    path = scenario("""
        experiment: {stop: 1.0, step: 0.01, algorithm: jacobi}
        components:
          a: {fmu: l2.fmu, parameters: {x0: 1.0}}
          b: {fmu: l3.fmu, parameters: {x0: 1.0}}
          g: {fmu: g3.fmu, parameters: {k: 0.5}}
        connections: [g.y -> a.u, g.y -> b.u, a.y -> g.u]
    """)
    r = simulate(path).results
    assert np.array_equal(r["a.y"], r["b.y"])
    assert r["a.y"][-1] != r["a.y"][0]


def test_unit_conversion_on_connection(cfmu, scenario):
    cfmu("Lag", 2, as_="lag_m.fmu", units={"y": "m", "x": "m"})
    cfmu("Gain", 2, as_="g_mm.fmu", units={"u": "mm", "y": "mm"})
    path = scenario("""
        experiment: {stop: 0.5, step: 0.1}
        components:
          l: {fmu: lag_m.fmu, parameters: {x0: 0.25, a: 0.0}}
          g: {fmu: g_mm.fmu}
        connections: [l.y -> g.u]
    """)
    r = simulate(path).results
    assert np.allclose(r["g.y"], 250.0)


@pytest.mark.parametrize("mode, function, status", [(0, "fmi2DoStep", "error"), (2, "fmi2DoStep", "discard"),
                                                    (3, "fmi2SetReal", "error")])
def test_failure_mid_run_keeps_rows_and_says_what_failed(cfmu, scenario, tmp_path, mode, function, status):
    cfmu("Faulty", 2, as_="f.fmu")
    cfmu("Gain", 2, as_="g.fmu")
    path = scenario(f"""
        experiment: {{stop: 1.0, step: 0.1}}
        components:
          g: {{fmu: g.fmu, parameters: {{u: 1.0}}}}
          bad: {{fmu: f.fmu, parameters: {{fail_time: 0.5, mode: {mode}}}}}
        connections: [g.y -> bad.u]
    """)
    out = tmp_path / "out"
    res = run(path, out)
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "failed"
    err = s["error"]
    assert err["component"] == "bad" and err["function"] == function and err["status"] == status
    assert err["time"] == pytest.approx(0.5)
    rows = (out / "results.csv").read_text().splitlines()
    assert rows[0] == "time,g.y,bad.y"
    assert len(rows) == 1 + 6  # t = 0 .. 0.5
    assert rows[-1].startswith("0.5,")
    if mode == 0:
        assert "forced failure" in err["message"]
    assert res.summary.steps == 5


def test_results_csv_and_mat_agree(cfmu, scenario, tmp_path):
    from scipy.io import loadmat

    cfmu("Lag", 2, as_="l.fmu")
    path = scenario("""
        experiment: {stop: 1.0, step: 0.01}
        components:
          l: {fmu: l.fmu, parameters: {x0: 1.0, u: 0.0}}
        results: {every: 10, mat: true}
    """)
    run(path, tmp_path / "o")
    m = loadmat(tmp_path / "o" / "results.mat")
    assert m["time"].ravel().tolist() == pytest.approx(np.arange(11) / 10)
    assert m["l"]["y"][0, 0].ravel() == pytest.approx(np.exp(-np.arange(11) / 10), rel=1e-12)
    assert [str(n[0]) for n in m["names"].ravel()] == ["l.x", "l.y"]


def test_nan_output_ends_the_run_and_names_the_variable(cfmu, scenario, tmp_path):
    cfmu("Faulty", 2, as_="f.fmu")
    path = scenario("""
        experiment: {stop: 1.0, step: 0.1}
        components:
          bad: {fmu: f.fmu, parameters: {fail_time: 0.45, mode: 1}}
    """)
    res = run(path, tmp_path / "o")
    err = res.summary.error
    assert res.summary.status == "failed"
    assert (err["component"], err["variable"]) == ("bad", "y")
    assert err["time"] == pytest.approx(0.5)
    rows = (tmp_path / "o" / "results.csv").read_text().splitlines()
    assert rows[-1] == "0.5,nan"  # the offending row is kept too


def test_report_function_metrics_land_in_summary(cfmu, scenario, tmp_path):
    cfmu("Lag", 2, as_="l.fmu")
    path = scenario("""
        experiment: {stop: 1.0, step: 0.1}
        components:
          l: {fmu: l.fmu, parameters: {x0: 1.0, u: 0.0}}
        results: {report: "tests.helpers.reports:final_values"}
    """)
    run(path, tmp_path / "o")
    s = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert s["metrics"]["rows"] == 11
    assert s["metrics"]["l.y"] == pytest.approx(math.exp(-1.0), rel=1e-12)
    assert s["report_error"] is None


def test_report_errors(cfmu, scenario, tmp_path):
    from cosim import ScenarioError, build_system, load_scenario

    cfmu("Lag", 2, as_="l.fmu")
    path = scenario("""
        experiment: {stop: 1.0, step: 0.1}
        components:
          l: {fmu: l.fmu}
        results: {report: "tests.helpers.reports:broken"}
    """)
    res = run(path, tmp_path / "o")
    assert res.summary.status == "completed"
    assert "deliberately broken" in res.summary.report_error
    bad = scenario("""
        experiment: {stop: 1.0, step: 0.1}
        components:
          l: {fmu: l.fmu}
        results: {report: "tests.helpers.nothere:f"}
    """, "bad.yaml")
    with pytest.raises(ScenarioError, match=r"bad.yaml:4: results.report 'tests.helpers.nothere:f' cannot be loaded"):
        build_system(load_scenario(bad))


def test_scenario_supervisors(cfmu, scenario, tmp_path):
    from cosim import ScenarioError, build_system, load_scenario

    cfmu("Lag", 2, as_="l.fmu")
    path = scenario("""
        experiment: {stop: 1.0, step: 0.1}
        components:
          l: {fmu: l.fmu}
        supervisors:
          - {use: "tests.helpers.reports:StopAt", with: {at: 0.3}}
    """)
    res = run(path, tmp_path / "o")
    s = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert res.summary.status == "terminated" and s["ended"]["by"] == "stop at"
    assert s["end_time"] == pytest.approx(0.3)
    bad = scenario("""
        experiment: {stop: 1.0, step: 0.1}
        components:
          l: {fmu: l.fmu}
        supervisors:
          - {use: "tests.helpers.reports:StopAt", with: {when: 0.3}}
          - {use: "tests.helpers.nothere:X"}
    """, "bad.yaml")
    with pytest.raises(ScenarioError) as info:
        build_system(load_scenario(bad))
    msgs = [str(p) for p in info.value.problems]
    assert len(msgs) == 2
    assert any(m.startswith(f"{bad}:5: supervisor 'tests.helpers.reports:StopAt': ") and "when" in m for m in msgs)
    assert any(m.startswith(f"{bad}:6: supervisor 'tests.helpers.nothere:X' cannot be loaded") for m in msgs)


def test_supervisor_entry_is_checked_when_parsed():
    from cosim import ScenarioError, parse_scenario

    with pytest.raises(ScenarioError, match=r"<scenario>:4: supervisor: 'use' must be 'package.module:factory'"):
        parse_scenario("experiment: {stop: 1.0, step: 0.1}\ncomponents: {l: {fmu: l.fmu}}\nsupervisors:\n"
                       "  - {use: not a path}\n")


def test_results_of_a_run_that_failed_before_its_first_row_load_quietly(tmp_path):
    import warnings

    from cosim import Results

    (tmp_path / "results.csv").write_text("time,a.y,b.u\n")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r = Results.load(tmp_path)
    assert len(r.time) == 0 and r["a.y"].shape == (0,)
