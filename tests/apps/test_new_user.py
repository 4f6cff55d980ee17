"""What a new user met (issue 23): tracebacks, hangs and nonsense accepted with exit 0.

Each case was a traceback, a hang or exit 0 on main; each is now one line and exit 2,
with nothing written (or, where the input is valid, a run that works).
"""

import json
import sys

import pytest

from coursekeeper.apps.cli import main


def one_line(capsys, *words):
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and "Traceback" not in err[0], err
    for w in words:
        assert w in err[0], (w, err[0])
    return err[0]


SMALL = "[campaign]\nduration_s = 5.0\n[grid]\nhs_m = [2.0]\ncontroller = [\"smc\"]\n"


@pytest.mark.parametrize("argv, words", [
    (["simulate", "--hs", "1_0"], ["--hs", "1_0"]),  # Python reads 1_0 as 10
    (["simulate", "--controllers", "smc,,asmc"], ["--controllers", "empty name"]),
    (["paper", "--duration", "1"], ["duration", "20 s"]),
    (["bench", "--runs", "5"], ["--runs", "--campaign"]),
    (["bench", "--env", "--campaign"], ["--env", "--campaign"]),
    (["bench", "--campaign", "--ships", "3"], ["--ships"]),
    (["shipsim", "--send", "127.0.0.1:10110", "--dt", "1", "--rate", "20"],
     ["--dt", "0.05"]),
    (["autopilot", "--send", "127.0.0.1:0"], ["--send", "port 0"]),
])
def test_nonsense_options_are_refused(argv, words, tmp_path, capsys):
    out = tmp_path / "o"
    extra = ["--out", str(out)] if argv[0] in ("simulate", "paper") else []
    assert main(argv + extra) == 2
    one_line(capsys, *words)
    assert not out.exists()


@pytest.mark.parametrize("text, words", [
    ('[vessel]\nname = "titanic"\n', ["vessel.name", "titanic"]),
    ('[sea]\nhull_csv = "nowhere.csv"\n', ["sea.hull_csv", "strip"]),
])
def test_nonsense_configurations_are_refused(text, words, tmp_path, capsys):
    """A bare unknown vessel name switched the loads from the RAO table to strip theory
    (1.79 -> 0.77 MN m) with exit 0; an unused hull table pointing nowhere passed."""
    cfg = tmp_path / "c.toml"
    cfg.write_text(text)
    assert main(["simulate", "--config", str(cfg), "--out", str(tmp_path / "o")]) == 2
    one_line(capsys, *words)


def test_an_own_ship_named_with_its_data_is_still_accepted():
    from coursekeeper.apps.config import disturbance_source, validate

    cfg = validate({"vessel": {"name": "patrol", "lpp_m": 40.0}})
    assert disturbance_source(cfg) == "strip"


@pytest.mark.parametrize("text, words", [
    ("", ["empty"]),
    (SMALL.replace("[2.0]", "[2.0, 2.0]"), ["grid.hs_m", "repeats 2.0"]),
])
def test_nonsense_campaigns_are_refused(text, words, tmp_path, capsys):
    path = tmp_path / "c.toml"
    path.write_text(text)
    assert main(["campaign", str(path), "--out", str(tmp_path / "o"), "--quiet"]) == 2
    one_line(capsys, *words)
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("args, words", [
    (["--scheduler", "garbage"], ["--scheduler", "garbage"]),  # ValueError on main
    (["--workers", "1000000"], ["--workers", "4 per CPU core"]),  # a hang on main
])
def test_campaign_cluster_options_are_checked_before_any_cluster(args, words, tmp_path,
                                                                 capsys):
    path = tmp_path / "c.toml"
    path.write_text(SMALL)
    assert main(["campaign", str(path), "--out", str(tmp_path / "o"), "--quiet", *args]) == 2
    one_line(capsys, *words)


def test_an_unreachable_scheduler_is_one_line_within_its_timeout(tmp_path, capsys,
                                                                 monkeypatch):
    pytest.importorskip("distributed")
    from coursekeeper.apps import cli_campaign

    monkeypatch.setattr(cli_campaign, "SCHEDULER_TIMEOUT_S", 1.0)
    path = tmp_path / "c.toml"
    path.write_text(SMALL)
    assert main(["campaign", str(path), "--out", str(tmp_path / "o"), "--quiet",
                 "--scheduler", "tcp://127.0.0.1:9"]) == 2  # 48 lines after 30 s on main
    one_line(capsys, "--scheduler", "cannot connect")


def test_closing_a_cluster_that_fails_to_close_ends_quietly():
    """Ctrl-C during a local cluster's shutdown raised distributed's 'dictionary changed
    size during iteration' on main."""
    from coursekeeper.apps.cli_campaign import _close_quietly

    class Broken:
        closed = 0

        def close(self):
            Broken.closed += 1
            raise RuntimeError("dictionary changed size during iteration")

    class Interrupted:
        def close(self):
            raise KeyboardInterrupt

    _close_quietly(Broken(), Interrupted())
    _close_quietly(None, Broken())
    assert Broken.closed == 2


@pytest.mark.parametrize("argv, module, extra", [
    (["bench", "--env"], "gymnasium", "rl"),
    (["hydro", "--out", "table.json"], "capytaine", "bem"),
])
def test_a_missing_extra_is_named_in_one_line(argv, module, extra, tmp_path, capsys,
                                              monkeypatch):
    """ModuleNotFoundError on main in the README's own [fast] install."""
    monkeypatch.setitem(sys.modules, module, None)  # import raises ImportError
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    one_line(capsys, module, f"coursekeeper[{extra}]")
    assert not (tmp_path / "table.json").exists()


def test_hydro_refuses_a_folder_before_solving(tmp_path, capsys, monkeypatch):
    """--out FOLDER --overwrite solved for minutes, then raised IsADirectoryError."""
    from coursekeeper.waves import bem

    def never(*a, **k):
        raise AssertionError("solved before checking --out")

    monkeypatch.setattr(bem, "compute_table", never)
    (tmp_path / "folder").mkdir()
    assert main(["hydro", "--out", str(tmp_path / "folder"), "--overwrite"]) == 2
    one_line(capsys, "folder")


def test_paper_in_calm_water_runs_and_says_what_is_not_defined(tmp_path, capsys):
    """--hs 0 is in range: ZeroDivisionError on main. Calm water runs; the yaw and rudder
    changes relative to ASMC's zero costs are reported as not defined, not judged."""
    out = tmp_path / "p"
    assert main(["paper", "--hs", "0", "--duration", "20", "--dt", "0.02", "--output-dt",
                 "0.1", "--report-seeds", "1", "--claim-seeds", "2", "--out", str(out)]) == 0
    err = capsys.readouterr().err
    assert "claim not judged: the NDO reduces the ASMC's yaw cost" in err
    doc = json.loads((out / "metrics.json").read_text())
    skipped = {c["claim"]: c["reason"] for c in doc["claims_skipped"]}
    assert any("calm water" in r for r in skipped.values())
    assert all(c["claim"] not in skipped for c in doc["claims"])
    report = (out / "report.md").read_text()
    assert "Not judged:" in report and "| nan |" not in report and "not defined" in report


def test_paper_with_one_law_names_the_claims_it_skips(tmp_path, capsys):
    """--controllers smc printed an empty claims table with exit 0 on main."""
    from coursekeeper.apps.claims import SEED_CLAIMS, skipped_claims

    study = {"keeping": {"smc": [{"yaw_cost": 1.0, "rudder_cost": 1.0,
                                  "saturated_fraction": 0.0}] * 2},
             "settling_time_s": {"smc": [8.0, 8.0]}}
    skipped = skipped_claims(study)
    assert len(skipped) == len(SEED_CLAIMS) + 2
    assert all("ran: smc" in c["reason"] for c in skipped)


# --------------------------------------------------------------------------------------
# --overwrite on single-file outputs replaces only what coursekeeper wrote


FOREIGN = b"#!/usr/bin/env python\nprint('my own script')\n"


@pytest.fixture
def zigzag_log(tmp_path):
    import numpy as np

    from coursekeeper.apps.manoeuvres import zigzag
    from coursekeeper.ship.vessel import NAVAL_VESSEL

    zz = zigzag(NAVAL_VESSEL.steering_model(), speed=NAVAL_VESSEL.speed, duration=100.0,
                dt=0.1)
    path = tmp_path / "log.csv"
    np.savetxt(path, np.column_stack([zz.t, np.rad2deg(zz.psi), np.rad2deg(zz.r),
                                      np.rad2deg(zz.delta)]), delimiter=",", comments="",
               header="t_s,psi_deg,r_deg_s,delta_deg", fmt="%.10g")
    return path


def test_identify_overwrite_keeps_a_users_file(zigzag_log, tmp_path, capsys):
    """On main --overwrite replaced any file, a user's .py included."""
    mine = tmp_path / "mine.py"
    mine.write_bytes(FOREIGN)
    assert main(["identify", str(zigzag_log), "--out", str(mine), "--overwrite",
                 "--quiet"]) == 2
    one_line(capsys, "mine.py", "kept")
    assert mine.read_bytes() == FOREIGN
    ours = tmp_path / "id.toml"  # its own output is replaced
    assert main(["identify", str(zigzag_log), "--out", str(ours), "--quiet"]) == 0
    first = ours.read_bytes()
    ours.write_bytes(first.replace(b"a1 = ", b"a1 =  "))
    assert main(["identify", str(zigzag_log), "--out", str(ours), "--overwrite",
                 "--quiet"]) == 0
    assert ours.read_bytes() == first


def test_autopilot_log_overwrite_keeps_a_users_file(tmp_path, capsys):
    from coursekeeper.apps.cli_realtime import _VoyageLog
    from coursekeeper.validation import InputError

    mine = tmp_path / "mine.csv"
    mine.write_bytes(b"t_s,psi_deg,r_deg_s,delta_deg\n0,1,2,3\n")
    with pytest.raises(InputError, match="kept"):
        _VoyageLog(str(mine), overwrite=True)
    assert mine.read_bytes() == b"t_s,psi_deg,r_deg_s,delta_deg\n0,1,2,3\n"
    ours = tmp_path / "voyage.csv"
    log = _VoyageLog(str(ours), overwrite=False)
    log.start()
    log.close()
    ours.write_text(ours.read_text() + "1,2,3,4,5\n")
    again = _VoyageLog(str(ours), overwrite=True)  # a previous voyage log: replaced,
    assert ours.read_text().endswith("1,2,3,4,5\n")  # once the pilot starts, not before
    again.start()
    again.close()
    assert ours.read_text() == "t_s,psi_deg,r_deg_s,delta_deg,order_deg\n"


def test_hydro_overwrite_keeps_a_users_file_and_replaces_a_table(tmp_path, capsys,
                                                                 monkeypatch):
    from coursekeeper.apps.output_folder import is_bem_table
    from coursekeeper.waves import bem

    mine = tmp_path / "table.json"
    mine.write_bytes(b'{"my": "data"}\n')
    monkeypatch.setattr(bem, "compute_table", lambda *a, **k: pytest.fail("solved first"))
    assert main(["hydro", "--out", str(mine), "--overwrite"]) == 2
    one_line(capsys, "table.json", "kept")
    assert mine.read_bytes() == b'{"my": "data"}\n'
    assert is_bem_table(bem.__file__.replace("waves/bem.py",
                                             "data/naval_vessel_bem_excitation.json"))
    assert not is_bem_table(mine)


def test_simulate_does_not_claim_the_papers_table_and_report_names_its_interval(tmp_path):
    out = tmp_path / "s"
    assert main(["simulate", "--controllers", "smc", "--duration", "5", "--dt", "0.05",
                 "--out", str(out), "--quiet"]) == 0
    assert not (out / "table1.md").read_text().startswith("# Table 1")
    from coursekeeper.apps.report import _sweep_note

    rows = [{"seed": s} for s in (1, 2, 3)]
    assert "3-seed 95 % interval" in _sweep_note(rows)
    assert "no interval" in _sweep_note([{"seed": 1}])


def test_bench_campaign_runs_bound_its_four_dof_part(monkeypatch, capsys):
    """--runs was ignored by the 4-DOF part of bench --campaign (500 runs whatever)."""
    from coursekeeper.apps import bench

    seen = {}
    monkeypatch.setattr(bench, "run_campaign_benchmark",
                        lambda **kw: seen.update(kw) or {"ok": True})
    assert main(["bench", "--campaign", "--runs", "7", "--duration", "2"]) == 0
    assert seen == {"runs": 7, "duration": 2.0, "four_dof_runs": 7}
    assert main(["bench", "--campaign", "--runs", "9000"]) == 0
    assert seen["four_dof_runs"] == 500


@pytest.mark.slow
def test_ctrl_c_while_a_local_cluster_starts_exits_130_in_two_lines(tmp_path):
    """SIGINT during campaign --workers gave distributed's tracebacks ('dictionary changed
    size during iteration', 'AssertionError: Status.init' from its exit hook) on main."""
    pytest.importorskip("distributed")
    import os
    import signal
    import subprocess
    import time

    path = tmp_path / "c.toml"
    path.write_text("[campaign]\nduration_s = 300.0\n[grid]\nhs_m = [2.0, 3.0, 4.0]\n"
                    "controller = [\"smc\"]\nseed = [1, 2, 3, 4]\n")
    code = "import sys; from coursekeeper.apps.cli import main; sys.exit(main(sys.argv[1:]))"
    proc = subprocess.Popen([sys.executable, "-c", code, "campaign", str(path), "--out",
                             str(tmp_path / "o"), "--workers", "2"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "OPENBLAS_NUM_THREADS": "1"})
    seen, t0 = [], time.monotonic()
    while time.monotonic() - t0 < 120:  # the cluster is up: its first line
        seen.append(proc.stderr.readline())
        if "dask:" in seen[-1] or not seen[-1]:
            break
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    err = "".join(seen) + err
    assert proc.returncode == 130, err
    assert "Traceback" not in err and "exception" not in err, err
    after = err.split("dask:", 1)[-1].strip().splitlines()[1:]  # below the client's line
    assert [x for x in after if "campaign:" not in x] == [
        "interrupted: finished chunks are kept; run the same command to resume",
        "interrupted"], err
