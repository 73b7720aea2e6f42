"""The ESD network from Python: a shipped network scenario runs with the same keys as the
command line, its Run carries a signal per volume and link, and its summary the reverse flows."""

import pathlib

import numpy as np

import surge

ROOT = pathlib.Path(__file__).resolve().parents[2]
SCENARIOS = ROOT / "examples" / "scenarios"


def shipped(name):
    text = (SCENARIOS / name).read_text()
    return text.replace("../maps/bigfanc.map", str(ROOT / "examples" / "maps" / "bigfanc.map"))


def test_a_slow_check_valve_passes_reverse_flow_and_the_run_carries_every_link():
    run = surge.run_scenario(shipped("esd_check_valve_slow.toml"), dt=0.5)
    names = run.signals
    for s in ["p_discharge_bar", "p_process_bar", "q_check_kg_s", "q_compressor_kg_s"]:
        assert s in names, s
    q = run.signal("q_check_kg_s")
    # Backwards through the check valve while it closes: the summary's number is the trace's.
    m = run.metrics
    assert m["max_check_valve_reverse_flow_kg_s"] > 20.0
    assert np.min(q) < -20.0
    assert abs(-np.min(q) - m["max_check_valve_reverse_flow_kg_s"]) < 0.05 * m["max_check_valve_reverse_flow_kg_s"]
    # The compressor's link is the loop's flow.
    assert np.allclose(run.signal("q_compressor_kg_s"), run.signal("phi_kg_s"))
    assert run.summary["expectations_failed"] == []


def test_the_ideal_check_valve_lets_nothing_back():
    text = shipped("esd_check_valve_slow.toml").replace('closing_time = "1.5 s"\n', "")
    text = text[: text.index("[expect]")]
    run = surge.run_scenario(text, dt=0.5)
    assert run.metrics["max_check_valve_reverse_flow"] == 0.0
    assert np.min(run.signal("q_check")) >= 0.0
    assert run.metrics["flow_reversal"] is False


def test_a_scenario_reads_its_map_relative_to_dir_as_the_command_line_does():
    text = (SCENARIOS / "esd_hot_bypass.toml").read_text()
    run = surge.run_scenario(text, dt=0.5, dir=str(SCENARIOS))
    assert run.summary["expectations_failed"] == []
    assert run.metrics["max_compressor_reverse_flow"] == 0.0


def test_a_scenario_error_names_its_key_and_line():
    text = '[disturbance]\nkind = "lag"\ntarget = 0.35\ntau = 1.0\n[controller]\nkind = "pd"\n[valve]\ntau = -1.0\n'
    try:
        surge.run_scenario(text)
    except surge.ScenarioError as e:
        assert e.key == "valve.tau" and e.line == 8, (e.key, e.line)
    else:
        raise AssertionError("valve.tau = -1 was taken")
    # From a dict there is no text: the key, no line.
    try:
        surge.run_scenario({"disturbance": {"kind": "lag", "target": 0.35, "tau": 1.0},
                            "controller": {"kind": "pd"}, "valve": {"tau": -1.0}})
    except surge.ScenarioError as e:
        assert e.key == "valve.tau" and e.line is None, (e.key, e.line)
    else:
        raise AssertionError("valve.tau = -1 was taken")
