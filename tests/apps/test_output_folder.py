"""Output folders: nothing the program did not write is ever deleted or overwritten."""

import json
import os
import stat

import pytest

import coursekeeper.apps.paper
import coursekeeper.apps.paper_outputs
import coursekeeper.apps.scenario_runs
from coursekeeper.apps.campaign import run_campaign, validate_campaign
from coursekeeper.apps.cli import main
from coursekeeper.apps.output_folder import MANIFEST_NAME, OutputFolder
from coursekeeper.validation import InputError

FAST = ["--duration", "2", "--dt", "0.02", "--output-dt", "0.1", "--controllers", "smc",
        "--quiet"]


def simulate(out, *extra):
    return main(["simulate", "--out", str(out), *FAST, *extra])


def snapshot(folder):
    """Every file below ``folder`` with its bytes."""
    return {p.relative_to(folder).as_posix(): p.read_bytes()
            for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.fixture
def no_simulation(monkeypatch):
    """Fail the test if a simulation starts (refusals must come before any work)."""
    def boom(*args, **kwargs):
        raise AssertionError("a simulation ran although the destination is refused")
    monkeypatch.setattr(coursekeeper.apps.scenario_runs, "run_scenario", boom)  # simulate
    monkeypatch.setattr(coursekeeper.apps.paper, "run_scenario", boom)  # paper's run_paper


def test_missing_folder_and_parents_are_made_with_ordinary_permissions(tmp_path):
    old = os.umask(0o022)
    try:
        out = tmp_path / "a" / "b" / "results"
        assert simulate(out) == 0
    finally:
        os.umask(old)
    assert (out / "metrics.json").is_file() and (out / MANIFEST_NAME).is_file()
    manifest = json.loads((out / MANIFEST_NAME).read_text())
    assert manifest["command"] == "simulate" and "metrics.json" in manifest["files"]
    assert stat.S_IMODE(out.stat().st_mode) == 0o755
    for path in out.iterdir():
        assert stat.S_IMODE(path.stat().st_mode) == 0o644, path.name
    assert sorted(p.name for p in tmp_path.rglob(".*tmp*")) == []  # no staging left


def test_empty_folder_is_used(tmp_path):
    out = tmp_path / "empty"
    out.mkdir()
    assert simulate(out) == 0
    assert (out / "table1.md").is_file()


def test_previous_output_is_replaced_only_with_overwrite(tmp_path, capsys):
    out = tmp_path / "results"
    assert simulate(out) == 0
    before = snapshot(out)
    assert simulate(out, "--seed", "2") == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--overwrite" in err[0] and str(out) in err[0]
    assert snapshot(out) == before
    assert simulate(out, "--seed", "2", "--overwrite") == 0
    assert snapshot(out)["metrics.json"] != before["metrics.json"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results"]  # nothing else left


def test_foreign_files_survive(tmp_path, capsys, no_simulation):
    # a folder of the user's own files, even with --overwrite
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("my thesis")
    (mine / "sub").mkdir()
    (mine / "sub" / "data.csv").write_text("1,2")
    for extra in ((), ("--overwrite",)):
        assert simulate(mine, *extra) == 2
        assert "holds no coursekeeper output" in capsys.readouterr().err
    assert snapshot(mine) == {"notes.txt": b"my thesis", "sub/data.csv": b"1,2"}
    # a plain file
    plain = tmp_path / "file.txt"
    plain.write_text("keep")
    assert simulate(plain, "--overwrite") == 2
    assert "not a folder" in capsys.readouterr().err and plain.read_text() == "keep"
    # a symbolic link to a folder
    link = tmp_path / "link"
    link.symlink_to(mine)
    assert simulate(link, "--overwrite") == 2
    assert "symbolic link" in capsys.readouterr().err
    # a repository
    repo = tmp_path / "repo"
    (repo / ".git").mkdir(parents=True)
    assert simulate(repo, "--overwrite") == 2
    assert "repository" in capsys.readouterr().err and (repo / ".git").is_dir()


def test_a_file_added_to_an_output_is_never_deleted(tmp_path, capsys):
    out = tmp_path / "results"
    assert simulate(out) == 0
    (out / "my_analysis.py").write_text("print(1)")
    assert simulate(out, "--overwrite") == 2
    assert "did not write (my_analysis.py)" in capsys.readouterr().err
    assert (out / "my_analysis.py").read_text() == "print(1)"


def test_another_commands_output_is_not_replaced(tmp_path, capsys, no_simulation):
    out = tmp_path / "results"
    out.mkdir()
    (out / MANIFEST_NAME).write_text(json.dumps(
        {"tool": "coursekeeper", "command": "paper", "files": []}))
    assert simulate(out, "--overwrite") == 2
    assert "'coursekeeper paper'" in capsys.readouterr().err


def test_protected_places_are_refused(tmp_path, monkeypatch, capsys, no_simulation):
    work = tmp_path / "home" / "work"
    work.mkdir(parents=True)
    (work / "keep.txt").write_text("x")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    monkeypatch.chdir(work)
    for target, why in ((".", "current folder"), ("..", "current folder"),
                        (str(tmp_path / "home"), "current folder"), ("/", "current folder"),
                        ("", "must name a folder")):
        assert simulate(target, "--overwrite") == 2, target
        assert why in capsys.readouterr().err, target
    elsewhere = tmp_path / "other"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    assert simulate(tmp_path / "home", "--overwrite") == 2
    assert "home folder" in capsys.readouterr().err
    assert (work / "keep.txt").read_text() == "x"


def test_unwritable_destination_is_refused_before_any_simulation(tmp_path, capsys,
                                                                 no_simulation):
    plain = tmp_path / "file.txt"
    plain.write_text("keep")
    assert simulate(plain / "results") == 2  # a parent that is a file
    assert "is not a folder" in capsys.readouterr().err
    assert simulate("/proc/coursekeeper-test/results") == 2  # not writable, even by root
    assert "cannot be written" in capsys.readouterr().err
    assert main(["paper", "--out", "/proc/coursekeeper-test/results", "--quiet"]) == 2
    assert main(["manoeuvres", "--out", str(plain), "--quiet"]) == 2


def test_failure_mid_run_leaves_nothing_behind(tmp_path, monkeypatch):
    def broken(*args, **kwargs):
        raise RuntimeError("disk full")  # a failure while writing, not an input error
    monkeypatch.setattr(coursekeeper.apps.paper_outputs, "write_paper_files", broken)
    with pytest.raises(RuntimeError):
        simulate(tmp_path / "new" / "results")
    assert list(tmp_path.iterdir()) == []  # no staging folder, no made parents


def test_library_write_respects_the_rules(tmp_path):
    out = tmp_path / "x"
    with OutputFolder(out, "simulate") as staging:
        (staging / "a.txt").write_text("1")
    with pytest.raises(InputError, match="--overwrite"):
        OutputFolder(out, "simulate")
    with OutputFolder(out, "simulate", overwrite=True) as staging:
        (staging / "b.txt").write_text("2")
    assert sorted(p.name for p in out.iterdir()) == [MANIFEST_NAME, "b.txt"]


SMALL = {"campaign": {"duration_s": 2.0, "dt_s": 0.02, "chunk_size": 2},
         "grid": {"controller": ["smc"], "seed": [1, 2, 3]}}


def test_campaign_folder_rules(tmp_path, capsys):
    camp = validate_campaign(SMALL)
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("mine")
    with pytest.raises(InputError, match="holds no coursekeeper output"):
        run_campaign(camp, mine, progress=False)
    assert snapshot(mine) == {"notes.txt": b"mine"}
    old = os.umask(0o022)
    try:
        out = run_campaign(camp, tmp_path / "c", progress=False)
    finally:
        os.umask(old)
    for path in (out / "runs.csv", out / "plan.json", *(out / "chunks").iterdir()):
        assert stat.S_IMODE(path.stat().st_mode) == 0o644, path  # not 0600
    first = (out / "runs.csv").read_bytes()
    assert run_campaign(camp, out, progress=False) == out  # resumes: all chunks done
    other = validate_campaign({**SMALL, "grid": {"controller": ["smc"], "seed": [4]}})
    with pytest.raises(InputError, match="another campaign"):
        run_campaign(other, out, progress=False)
    (out / "README.txt").write_text("my notes")
    with pytest.raises(InputError, match="did not write"):
        run_campaign(other, out, progress=False, overwrite=True)
    (out / "README.txt").unlink()
    run_campaign(other, out, progress=False, overwrite=True)
    assert (out / "runs.csv").read_bytes() != first
    assert len((out / "runs.csv").read_text().splitlines()) == 2
    assert sorted(p.name for p in (out / "chunks").iterdir()) == ["chunk-00000.json"]
    assert main(["campaign", str(tmp_path / "missing.toml"), "--out", str(mine)]) == 2


def test_a_crafted_manifest_cannot_reach_outside_its_folder(tmp_path):
    """Entries with '..' or an absolute path make the manifest invalid: nothing is deleted."""
    thesis = tmp_path / "thesis.tex"
    thesis.write_text("years of work")
    out = tmp_path / "results"
    out.mkdir()
    for files in (["../thesis.tex"], [str(thesis)], ["a/../../thesis.tex"]):
        (out / MANIFEST_NAME).write_text(json.dumps(
            {"tool": "coursekeeper", "command": "simulate", "files": files}))
        with pytest.raises(InputError, match="holds no coursekeeper output"):
            OutputFolder(out, "simulate", overwrite=True)
    assert thesis.read_text() == "years of work"


def test_patterns_do_not_claim_files_in_subfolders_nor_user_folders(tmp_path):
    camp = validate_campaign(SMALL)
    out = run_campaign(camp, tmp_path / "c", progress=False)
    (out / "photos").mkdir()
    (out / "photos" / "holiday.png").write_bytes(b"png")  # '*.png' is the top level only
    with pytest.raises(InputError, match="did not write"):
        run_campaign(camp, out, progress=False, overwrite=True)
    (out / "photos" / "holiday.png").unlink()
    with pytest.raises(InputError, match="did not write \\(photos\\)"):  # an empty folder
        run_campaign(camp, out, progress=False, overwrite=True)
    assert (out / "photos").is_dir()


def test_a_file_saved_into_a_running_campaign_is_not_adopted(tmp_path):
    camp = validate_campaign(SMALL)
    out = tmp_path / "c"

    def save_notes(index):
        (out / "notes.txt").write_text("mine")

    run_campaign(camp, out, progress=False, on_chunk=save_notes)
    manifest = json.loads((out / MANIFEST_NAME).read_text())
    assert "notes.txt" not in manifest["files"]
    other = validate_campaign({**SMALL, "grid": {"controller": ["smc"], "seed": [4]}})
    with pytest.raises(InputError, match="did not write \\(notes.txt\\)"):
        run_campaign(other, out, progress=False, overwrite=True)
    assert (out / "notes.txt").read_text() == "mine"


def test_an_empty_folder_of_the_users_survives_overwrite(tmp_path):
    out = tmp_path / "results"
    with OutputFolder(out, "simulate") as staging:
        (staging / "a.txt").write_text("1")
    (out / "my_empty_dir").mkdir()
    with pytest.raises(InputError, match="did not write \\(my_empty_dir\\)"):
        OutputFolder(out, "simulate", overwrite=True)
    assert (out / "my_empty_dir").is_dir()


def test_a_link_to_the_current_folder_is_the_current_folder(tmp_path, monkeypatch):
    real = tmp_path / "real" / "out"
    real.mkdir(parents=True)
    (tmp_path / "lnk").symlink_to(tmp_path / "real")
    monkeypatch.chdir(real)
    with pytest.raises(InputError, match="current folder"):
        OutputFolder(tmp_path / "lnk" / "out", "simulate", overwrite=True)
    assert real.is_dir()
