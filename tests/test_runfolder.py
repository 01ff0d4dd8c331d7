"""Run folders: nothing the run did not create is lost, checkpoints cannot run code, resume checks first."""

from __future__ import annotations

import hashlib
import io
import json
import os
import pickle
import stat
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from test_cli import FAST, clean_env, evo

from evoframework import Campaign, Evaluator
from evoframework.files import write_atomic
from evoframework.hooks import Checkpoint, HistoryCSV, RunFolderError, read_history
from evoframework.statefile import StateFileError, decode_state, encode_state

QUICK = FAST + ["plot=false", "replay=false"]


def folder_bytes(folder: Path) -> dict[str, str]:
    return {
        str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(folder.rglob("*"))
        if p.is_file()
    }


def one_error_line(proc) -> str:
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), proc.stderr
    return lines[0]


# ---------------------------------------------------------------------- never destroy
def test_config_error_keeps_the_users_folder_its_parents_and_the_cwd(tmp_path):
    """The issue's case: lab_notes.log, both folders and work/ itself used to be deleted."""
    work = tmp_path / "work"
    notes = work / "experiments" / "mylogs" / "lab_notes.log"
    notes.parent.mkdir(parents=True)
    notes.write_text("day 1: the gantry oscillates\n")
    proc = evo(["strategy.population_size=0", "hydra.run.dir=experiments/mylogs"], work)
    assert proc.returncode == 2
    one_error_line(proc)
    assert notes.read_text() == "day 1: the gantry oscillates\n"
    assert work.is_dir()
    # a pre-existing empty folder survives too; what this invocation created goes, up to what existed
    (work / "empty").mkdir()
    assert evo(["strategy.population_size=0", "hydra.run.dir=empty"], work).returncode == 2
    assert (work / "empty").is_dir()
    assert evo(["strategy.population_size=0", "hydra.run.dir=new/deep/run"], work).returncode == 2
    assert not (work / "new").exists() and work.is_dir()


def test_two_runs_started_together_get_their_own_complete_folders(tmp_path):
    env = clean_env()
    procs = [
        subprocess.Popen(
            [sys.executable, "-m", "evoframework", *QUICK],
            cwd=tmp_path,
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for _ in range(2)
    ]
    for p in procs:
        _, err = p.communicate(timeout=300)
        assert p.returncode == 0, err
    runs = sorted(p for p in (tmp_path / "outputs").glob("*/*") if p.is_dir())
    assert len(runs) == 2, runs
    for run in runs:
        assert json.loads((run / "result.json").read_text())["generations_run"] == 4
        assert len((run / "history.csv").read_text().splitlines()) == 5


def test_reusing_a_run_folder_is_refused_and_changes_nothing(tmp_path):
    assert evo(QUICK + ["hydra.run.dir=r"], tmp_path).returncode == 0
    before = folder_bytes(tmp_path / "r")
    proc = evo(QUICK + ["seed=5", "hydra.run.dir=r"], tmp_path)
    assert proc.returncode == 2
    assert "resume=" in one_error_line(proc)
    assert folder_bytes(tmp_path / "r") == before


# ---------------------------------------------------------------------- security
class _RunsCommand:
    def __init__(self, marker: Path):
        self.marker = marker

    def __reduce__(self):
        return (os.system, (f"touch {self.marker}",))


def test_crafted_checkpoints_run_nothing(tmp_path):
    marker = tmp_path / "owned"
    payload = pickle.dumps({"format": 1, "campaign": _RunsCommand(marker)})
    # an array typed as objects (what numpy would unpickle) is refused by its type alone
    import struct

    from evoframework.statefile import MAGIC

    body = pickle.dumps([_RunsCommand(marker)])
    text = json.dumps(
        {"format": "evoframework-checkpoint", "version": 2, "state": {"x": {"__array__": ["|O", [1], 0, len(body)]}}}
    ).encode()
    buffer = io.BytesIO(MAGIC + struct.pack("<Q", len(text)) + text + body)
    for crafted in (payload, buffer.getvalue()):
        with pytest.raises(StateFileError):
            decode_state(crafted)
        path = tmp_path / "checkpoint.evo"
        path.write_bytes(crafted)
        assert not marker.exists()
        with pytest.raises(ValueError):
            Checkpoint.load(path)
    assert not marker.exists()


def test_resume_and_tournament_refuse_a_pickle_checkpoint_without_loading_it(tmp_path):
    assert evo(QUICK + ["hydra.run.dir=run"], tmp_path).returncode == 0
    run = tmp_path / "run"
    marker = tmp_path / "owned"
    for slot in Checkpoint.slots(run / "checkpoint.evo"):
        slot.unlink(missing_ok=True)
    (run / "checkpoint.pkl").write_bytes(pickle.dumps(_RunsCommand(marker)))
    before = folder_bytes(run)
    proc = evo(["resume=run", "campaign.generations=6"], tmp_path)
    assert proc.returncode == 2 and "pickle" in one_error_line(proc)
    tour = evo(["run"], tmp_path, module="evoframework.strategies.coevolution.tournament")
    assert tour.returncode == 2 and "pickle" in one_error_line(tour)
    assert not marker.exists()
    assert folder_bytes(run) == before


def test_state_format_round_trips_exactly():
    rng = np.random.default_rng(5)
    state = {
        "rng": rng.bit_generator.state,  # 128-bit integers
        "x": rng.standard_normal((3, 2)),
        "ints": np.arange(4, dtype=np.int32),
        "scalar": np.float64(0.1),
        "pair": (1, "a"),
        "by_int": {0: [1.5, float("nan"), float("inf")], "__dunder": None},
        "empty": np.zeros((0, 3)),
    }
    back = decode_state(encode_state(state))
    assert back["rng"] == state["rng"] and back["pair"] == (1, "a")
    np.testing.assert_array_equal(back["x"], state["x"])
    assert back["ints"].dtype == np.int32 and back["empty"].shape == (0, 3)
    assert type(back["scalar"]) is np.float64 and back["scalar"] == 0.1
    assert back["by_int"][0][0] == 1.5 and np.isnan(back["by_int"][0][1]) and back["by_int"]["__dunder"] is None
    with pytest.raises(TypeError, match="state.bad"):
        encode_state({"bad": object()})


def test_write_atomic_permissions_and_no_temp_left(tmp_path):
    mask = os.umask(0o027)
    os.umask(mask)
    path = write_atomic(tmp_path / "f.txt", "x")
    assert stat.S_IMODE(path.stat().st_mode) == 0o666 & ~mask
    assert [p.name for p in tmp_path.iterdir()] == ["f.txt"]


# ---------------------------------------------------------------------- resume checks first
@pytest.fixture(scope="module")
def finished_run(tmp_path_factory):
    root = tmp_path_factory.mktemp("resume")
    proc = evo(QUICK + ["campaign.generations=3", "seed=7", "hydra.run.dir=part"], root)
    assert proc.returncode == 0, proc.stderr
    return root / "part"


@pytest.mark.parametrize(
    "damage",
    ["empty checkpoint", "truncated checkpoint", "malformed config", "short history"],
)
def test_damaged_resume_folder_is_one_line_and_untouched(tmp_path, finished_run, damage):
    import shutil

    run = tmp_path / "run"
    shutil.copytree(finished_run, run)
    slots, config = Checkpoint.slots(run / "checkpoint.evo"), run / "config.yaml"
    if damage == "empty checkpoint":  # both slots: with one whole, the resume uses it
        for slot in slots:
            slot.write_bytes(b"")
    elif damage == "truncated checkpoint":
        for slot in slots:
            slot.write_bytes(slot.read_bytes()[:200])
    elif damage == "malformed config":
        config.write_text("problem: [unclosed\n")
    else:
        (run / "history.csv").write_text((run / "history.csv").read_text().splitlines()[0] + "\n")
    before = folder_bytes(run)
    proc = evo(["resume=run", "campaign.generations=5"], tmp_path)
    assert proc.returncode == 2
    assert "resume" in one_error_line(proc)
    assert folder_bytes(run) == before


def test_checkpoint_of_another_run_is_refused_before_anything_is_written(tmp_path, finished_run):
    import shutil

    other = evo(QUICK + ["campaign.generations=2", "seed=8", "strategy=cmaes", "hydra.run.dir=other"], tmp_path)
    assert other.returncode == 0, other.stderr
    run = tmp_path / "run"
    shutil.copytree(finished_run, run)
    for mine, theirs in zip(
        Checkpoint.slots(run / "checkpoint.evo"), Checkpoint.slots(tmp_path / "other" / "checkpoint.evo")
    ):
        shutil.copy(theirs, mine)
    before = folder_bytes(run)
    proc = evo(["resume=run", "campaign.generations=5"], tmp_path)
    assert proc.returncode == 2
    assert "another run" in one_error_line(proc)
    assert folder_bytes(run) == before


def test_resume_refuses_a_changed_objective_naming_the_key(tmp_path, finished_run):
    import shutil

    run = tmp_path / "run"
    shutil.copytree(finished_run, run)
    before = folder_bytes(run)
    for override, key in (
        ("strategy.population_size=32", "strategy.population_size"),
        ("problem.time_limit=2.0", "problem.time_limit"),
        ("strategy=cmaes", "strategy"),
    ):
        proc = evo(["resume=run", override], tmp_path)
        assert proc.returncode == 2
        assert one_error_line(proc).startswith(f"error: {key}: cannot change on resume")
    assert folder_bytes(run) == before


def test_retyped_command_resumes_records_changes_and_repairs_a_torn_row(tmp_path, finished_run):
    import shutil

    full = evo(QUICK + ["campaign.generations=6", "seed=7", "hydra.run.dir=full"], tmp_path)
    assert full.returncode == 0, full.stderr
    run = tmp_path / "run"
    shutil.copytree(finished_run, run)
    with open(run / "history.csv", "a") as f:
        f.write("3,40,0.1")  # a row torn by a crash
    # the original command, retyped, plus resume= and a longer generation limit
    proc = evo(["strategy=ga", "problem=gantry", *QUICK, "seed=7", "resume=run", "campaign.generations=6"], tmp_path)
    assert proc.returncode == 0, proc.stderr
    rows = lambda p: [r.split(",")[:6] for r in (p / "history.csv").read_text().splitlines()]
    assert rows(run) == rows(tmp_path / "full")
    assert yaml.safe_load((run / "config.yaml").read_text())["campaign"]["generations"] == 6
    log = yaml.safe_load((run / "resume.log").read_text())
    assert log[0]["generation"] == 3
    assert log[0]["changes"] == [{"key": "campaign.generations", "old": 3, "new": 6}]


# ---------------------------------------------------------------------- history and full disks
def test_read_history_drops_a_torn_row_and_refuses_missing_rows(tmp_path, sphere):
    from evoframework.strategies.ga import GeneticAlgorithm

    path = tmp_path / "history.csv"
    campaign = Campaign(
        GeneticAlgorithm(sphere.spec, population_size=8, seed=1),
        Evaluator(sphere),
        generations=5,
        hooks=[HistoryCSV(path)],
    )
    campaign.run()
    text = path.read_text()
    path.write_text(text + "5,48,0.")
    records = read_history(path, 5)
    assert [r.best for r in records] == [r.best for r in campaign.history]
    assert records[-1].wall_seconds == campaign.history[-1].wall_seconds
    with pytest.raises(ValueError, match="5 whole rows"):
        read_history(path, 6)


def test_full_disk_mid_run_names_the_file_and_the_last_checkpoint_resumes(tmp_path, sphere):
    from evoframework.strategies.ga import GeneticAlgorithm

    from evoframework.campaign import Hook

    history = HistoryCSV(tmp_path / "history.csv")
    checkpoint = Checkpoint(tmp_path / "checkpoint.evo", history=history)

    class DiskFills(Hook):
        def on_generation(self, campaign, record, batch):
            if campaign.algorithm.generation == 3:  # the kernel's ENOSPC from now on
                history._file = open("/dev/full", "a")

    make = lambda: Campaign(
        GeneticAlgorithm(sphere.spec, population_size=8, seed=1), Evaluator(sphere, seed=2), generations=6
    )
    campaign = make()
    campaign.hooks = [DiskFills(), history, checkpoint]
    with pytest.raises(RunFolderError, match="history.csv"):
        campaign.run()
    saved = Checkpoint.load(tmp_path / "checkpoint.evo")["campaign"]
    assert saved["algorithm"]["generation"] == 2
    resumed = make()
    resumed.set_state(saved, read_history(tmp_path / "history.csv", saved["history_length"]))
    resumed.hooks = [HistoryCSV(tmp_path / "history.csv"), Checkpoint(tmp_path / "checkpoint.evo")]
    result = resumed.run()
    full = make().run()
    assert (result.fitness, result.evaluations) == (full.fitness, full.evaluations)
    assert not list(tmp_path.glob(".*.tmp"))


def test_stale_temp_files_of_an_interrupted_write_are_removed(tmp_path, sphere):
    from evoframework.strategies.ga import GeneticAlgorithm

    stale = tmp_path / ".checkpoint.evo.k2j3.tmp"
    stale.write_bytes(b"half")
    mine = tmp_path / "notes.tmp"
    mine.write_text("keep")
    Campaign(
        GeneticAlgorithm(sphere.spec, population_size=6, seed=1),
        Evaluator(sphere),
        generations=2,
        hooks=[Checkpoint(tmp_path / "checkpoint.evo")],
    ).run()
    assert not stale.exists() and mine.read_text() == "keep"


@pytest.mark.parametrize("text", ["", "problem: [unclosed\n", "- a list\n", "seed: 1\n", "\x00\xff"])
def test_empty_or_malformed_run_config_is_one_clean_error(tmp_path, text):
    from evoframework.errors import ConfigError
    from evoframework.runfolder import load_run_config

    (tmp_path / "config.yaml").write_text(text)
    with pytest.raises(ConfigError, match="^resume: ") as info:
        load_run_config(tmp_path)
    assert "\n" not in str(info.value)


def test_moved_run_folder_resumes_and_replays_with_its_own_model_copy(tmp_path):
    import shutil

    from evoframework.problems.gantry import MODEL
    from evoframework.problems.mjcf_pid.description import _package_folder

    work = tmp_path / "work"
    work.mkdir()
    model = work / "my_gantry.xml"
    shutil.copy(_package_folder("model", MODEL), model)
    proc = evo(QUICK + ["campaign.generations=2", "problem.model=my_gantry.xml", "hydra.run.dir=run"], work)
    assert proc.returncode == 0, proc.stderr
    record = yaml.safe_load((work / "run" / "model" / "model.yaml").read_text())
    assert record["sha256"] == hashlib.sha256(model.read_bytes()).hexdigest()
    moved = tmp_path / "elsewhere" / "run"
    shutil.move(work / "run", moved)
    shutil.rmtree(work)  # the original model is gone too
    resumed = evo([f"resume={moved}", "campaign.generations=3"], tmp_path)
    assert resumed.returncode == 0, resumed.stderr
    assert "WARNING: using the run's copy of the model" in resumed.stderr  # logged, not printed
    run_log = (moved / "run.log").read_text()  # the resumed run's own log continues, the note included
    assert "copy of the model" in run_log and f"resuming {moved} at generation 2" in run_log
    assert run_log.index("generation 0") < run_log.index("resuming")
    assert json.loads((moved / "result.json").read_text())["generations_run"] == 3
    replayed = evo([str(moved)], tmp_path, module="evoframework.replay")
    assert replayed.returncode == 0, replayed.stderr
    (moved / "model" / "my_gantry.xml").write_text("<mujoco/>")  # the copy altered: refused, one line
    again = evo([str(moved)], tmp_path, module="evoframework.replay")
    assert again.returncode == 2 and "altered" in one_error_line(again)


def test_a_torn_newest_checkpoint_falls_back_to_the_other_slot(tmp_path, sphere):
    from evoframework.strategies.ga import GeneticAlgorithm

    path = tmp_path / "checkpoint.evo"
    make = lambda: Campaign(
        GeneticAlgorithm(sphere.spec, population_size=6, seed=1), Evaluator(sphere, seed=2), generations=3
    )  # noqa: E731
    campaign = make()
    campaign.hooks = [Checkpoint(path, sync_seconds=0)]
    campaign.run()  # saves after generations 1, 2, 3 and at the end: sequences 0..3
    newest = max(Checkpoint.slots(path), key=lambda p: decode_state(p.read_bytes())["sequence"])
    older = Checkpoint.load(path)["sequence"] - 1
    data = bytearray(newest.read_bytes())
    data[-5] ^= 0xFF  # a torn write: same length, other bytes
    newest.write_bytes(bytes(data))
    with pytest.raises(StateFileError, match="checksum"):
        decode_state(bytes(data))
    assert Checkpoint.load(path)["sequence"] == older
    for slot in Checkpoint.slots(path):
        slot.write_bytes(b"")
    with pytest.raises(ValueError, match="empty"):
        Checkpoint.load(path)
