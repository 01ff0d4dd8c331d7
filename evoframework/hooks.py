"""Standard campaign hooks: history, checkpoints, run outputs, live progress.

Each is a small :class:`~evoframework.campaign.Hook`; the CLI attaches them
all to a run folder, a notebook user picks the ones they want.
"""

from __future__ import annotations

import csv
import io
import logging
import math
import os
import struct
import sys
import time
import weakref
from pathlib import Path
from typing import IO, Any

from evoframework.campaign import Campaign, CampaignResult, GenerationRecord, Hook
from evoframework.checkpoint_log import CheckpointLog, encode_entry
from evoframework.errors import ConfigError, require_bool
from evoframework.evaluation import EvaluationBatch
from evoframework.files import (
    DATA_LIMIT,
    diagnosed,
    fsync_folder,
    read_limited,
    remove_stale_temps,
    short_write,
    write_atomic,
    write_json,
    write_yaml,
)
from evoframework.statefile import RepeatedState, StateFileError, decode_state

log = logging.getLogger(__name__)

HISTORY_COLUMNS = (
    "generation",
    "evaluations",
    "best",
    "mean",
    "std",
    "best_so_far",
    "wall_seconds",
    "evaluations_per_second",
    "failed",
    "clipped",
    "errors",
    "median",
    "q25",
    "q75",
)

CHECKPOINT_NAME = "checkpoint.evo"
#: the second slot: checkpoints alternate between the two, so one is always whole
SECOND_SLOT_SUFFIX = ".b"
#: the generation log beside the checkpoint (see Checkpoint): the generations since its newest slot
LOG_SUFFIX = ".log"
#: the pickle checkpoints of earlier versions: recognised, never loaded (loading a pickle can run code)
LEGACY_CHECKPOINT_NAME = "checkpoint.pkl"


class HistoryCSV(Hook):
    """``history.csv``: one row per generation, appended whole as it happens.

    Columns beyond the standard ones come from the algorithm's
    ``generation_info`` (restart number, step size, ...); when a new one first
    appears (a restart wrapper's ``regime`` after the first restart, say) the
    file is rewritten from the campaign's history so every column has its
    header. At the start (also of a resumed run, whose history was read back
    up to its checkpoint by :func:`read_history`) the file is rewritten
    atomically from the campaign's history: generations that ran after the last
    checkpoint, and a row torn by a crash, are dropped.

    Rows reach the operating system at once (a killed process loses none);
    :meth:`sync` makes them durable, which :class:`Checkpoint` does before each
    checkpoint so the rows a checkpoint needs are always on disk.
    """

    def __init__(self, path: str | Path):
        self.path = Path(path)
        self._file: IO[str] | None = None
        self._columns: list[str] = list(HISTORY_COLUMNS)

    def on_start(self, campaign: Campaign) -> None:
        self._rewrite(campaign.history)

    def _rewrite(self, history: list[GenerationRecord]) -> None:
        self.close()
        extras = list(dict.fromkeys(k for r in history for k in r.extra))
        self._columns = list(HISTORY_COLUMNS) + extras
        text = io.StringIO()
        writer = csv.writer(text)
        writer.writerow(self._columns)
        for record in history:
            writer.writerow(self._row(record))
        write_atomic(self.path, text.getvalue())
        self._file = open(self.path, "a", newline="")

    def _row(self, record: GenerationRecord) -> list[Any]:
        return [getattr(record, c) if c in HISTORY_COLUMNS else record.extra.get(c, "") for c in self._columns]

    def on_generation(self, campaign: Campaign, record: GenerationRecord, batch: EvaluationBatch) -> None:
        if any(key not in self._columns for key in record.extra):
            self._rewrite(campaign.history)  # campaign.history already ends with this record
            return
        line = io.StringIO()
        csv.writer(line).writerow(self._row(record))
        try:
            self._file.write(line.getvalue())  # one write of a whole row
            self._file.flush()
        except OSError as exc:
            raise RunFolderError(self.path, exc) from None

    def sync(self) -> None:
        if self._file is not None:
            try:
                self._file.flush()
                os.fsync(self._file.fileno())
            except OSError as exc:
                raise RunFolderError(self.path, exc) from None

    def close(self) -> None:
        if self._file is not None:
            try:
                self._file.close()
            except OSError:
                pass  # the error was reported when the row was written
            self._file = None

    def on_end(self, campaign: Campaign, result: CampaignResult) -> None:
        self.sync()
        self.close()


def read_history(path: str | Path, generations: int, extra: int = 0) -> list[GenerationRecord]:
    """The first ``generations`` rows of a ``history.csv`` as records (a resume's history).

    Raises :class:`ValueError` when the file holds fewer whole rows. Up to
    ``extra`` more rows follow when the file has them whole (the generations a
    :class:`Checkpoint`'s log replays). Numbers come back as the numbers that
    were written (Python's float repr round-trips), so a resumed run's
    history.csv is byte-identical to an uninterrupted one's.
    """
    path = Path(path)
    if generations + extra == 0:
        return []
    try:
        text = read_limited(path, DATA_LIMIT, "resume").decode()
    except (ConfigError, UnicodeDecodeError) as exc:
        if generations == 0 and not (isinstance(exc, ConfigError) and path.exists()):
            return []
        raise ValueError(f"cannot read {path.name} ({getattr(exc, 'allowed', exc)})") from None
    lines = text.splitlines(keepends=True)
    if lines and not lines[-1].endswith("\n"):
        lines.pop()  # a row torn by a crash or a full disk
    try:
        rows = list(csv.reader(lines))
    except csv.Error as exc:  # a field longer than csv's limit (128 KiB)
        raise ValueError(f"{path.name} is not a history ({exc})") from None
    if not rows or list(rows[0][: len(HISTORY_COLUMNS)]) != list(HISTORY_COLUMNS):
        if generations == 0:
            return []
        raise ValueError(f"{path.name} has no evoframework header")
    header, body = rows[0], rows[1 : generations + 1]
    if len(body) < generations or any(len(r) != len(header) for r in body):
        raise ValueError(f"{path.name} holds {len(body)} whole rows; the checkpoint needs {generations}")
    records = []
    for i, row in enumerate(rows[1 : generations + extra + 1]):
        record = _history_row(header, row, i) if len(row) == len(header) else None
        if record is None or record.generation != i:
            if i >= generations:
                break  # the generations after the checkpoint's own: as many as are whole
            if record is None:
                raise ValueError(f"{path.name} row {i + 1} is malformed")
            raise ValueError(f"{path.name} row {i + 1} is generation {record.generation}, expected {i}")
        records.append(record)
    return records


def _history_row(header: list[str], row: list[str], i: int) -> GenerationRecord | None:
    values = dict(zip(header, row))
    try:
        return GenerationRecord(
            **{c: _COLUMN_TYPES[c](values[c]) for c in HISTORY_COLUMNS},
            extra={k: _parse_cell(v) for k, v in values.items() if k not in HISTORY_COLUMNS and v != ""},
        )
    except ValueError:
        return None


def _column_types() -> dict[str, Any]:
    """Each standard column's type, from GenerationRecord's annotations (int, float or str)."""
    import dataclasses

    kinds = {"int": int, "float": float, "str": str}
    return {
        f.name: kinds[str(f.type).split()[0]] for f in dataclasses.fields(GenerationRecord) if f.name in HISTORY_COLUMNS
    }


_COLUMN_TYPES = _column_types()


def _parse_cell(text: str) -> Any:
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


class Checkpoint(Hook):
    """Makes every generation recoverable: a full checkpoint now and then, a log entry for the others.

    **Full checkpoints.** The file (``checkpoint.evo``, see
    :mod:`evoframework.statefile`) holds JSON and numpy arrays only, so loading
    it cannot run code. It holds the state, not the history: that is in
    ``history.csv``, which a resume reads back, so a checkpoint costs the same
    at generation 10 as at 10,000. ``fingerprint`` is stored with the state so
    a resume can tell a checkpoint of another run. Checkpoints alternate
    between two files, ``checkpoint.evo`` and ``checkpoint.evo.b``, each
    rewritten in place: the other one always holds the previous checkpoint
    whole, a torn one fails its checksum, and the reader takes the newest whole
    one. No file is created or renamed per generation (a rename over a file
    costs milliseconds on ext4, and stalls behind other processes' journal
    commits).

    **The generation log.** A full checkpoint is written every ``every``
    generations, but at most one per ``min_interval`` seconds (one second),
    at most ``MAX_LOGGED`` generations apart, and less often when it is dear:
    never more than about ``SNAPSHOT_SHARE`` (5 %) of the run's time. Every
    generation in between is logged in
    ``checkpoint.evo.log`` (:mod:`evoframework.checkpoint_log`): what the
    algorithm was told (fitness, metrics), the seed the evaluator drew, a
    checksum of the genomes the algorithm asked for -- a few hundred bytes,
    whatever the size of the state. A resume loads the newest full checkpoint
    and replays the log (ask, check the genomes against the checksum, draw the
    seed again, tell the logged results): no evaluation is
    repeated, and the state is the run's after its last logged generation, bit
    for bit. A log that does not fit (another run's, altered) is replayed up to
    where it stops fitting; the rest is evaluated again. ``min_interval=0``
    with ``every=1``: a full checkpoint after every generation (no log
    entries). ``log=False``: full checkpoints only, so a kill loses the
    generations since the last one. A stateful problem (:meth:`Problem.state
    <evoframework.evaluation.Problem.state>`) gets a full checkpoint instead of
    each log entry: its state changes with every generation's whole batch.

    **Durability.** Against a power failure a checkpoint needs fsyncs (the
    file or log, and ``history``, the run's :class:`HistoryCSV`); they happen
    when ``sync_seconds`` have passed since the last durable one, and at the
    end. ``0`` syncs every generation.
    """

    #: seconds between full checkpoints at least (``min_interval``'s default): the log holds the generations between
    MIN_INTERVAL = 1.0
    #: the largest share of a run's time full checkpoints may take (a dear one is written less often)
    SNAPSHOT_SHARE = 0.05
    #: generations the log may hold before the next full checkpoint (bounds the replay on resume)
    MAX_LOGGED = 1000
    #: and the bytes it may hold (large populations)
    MAX_LOG_BYTES = 1 << 24

    def __init__(
        self,
        path: str | Path,
        every: int = 1,
        history: HistoryCSV | None = None,
        fingerprint: dict | None = None,
        sync_seconds: float = 1.0,
        min_interval: float | None = None,
        log: bool = True,
    ):
        self.path = Path(path)
        self.every = max(1, int(every))
        self.history = history
        self.fingerprint = dict(fingerprint or {})
        self.sync_seconds = float(sync_seconds)
        self.min_interval = self.MIN_INTERVAL if min_interval is None else float(min_interval)
        self.log = bool(log)
        self._synced_at = -float("inf")
        self._full_due: float | None = None  # when the next full checkpoint is due (monotonic seconds)
        self._slot, self._sequence = 0, 0
        # each slot's open file and its length, kept open for the run: a save is then one pwrite
        self._files = _SlotFiles(Checkpoint.slots(self.path))
        self._log = CheckpointLog(Checkpoint.log_path(self.path))
        self._encoder: RepeatedState | None = None
        weakref.finalize(self, self._files.close)  # a run that died of an exception never reaches on_end
        weakref.finalize(self, self._log.close)

    def on_start(self, campaign: Campaign) -> None:
        self._files.close()
        self._log.close()
        remove_stale_temps(self.path)  # left by a process killed in the middle of a write (older versions)
        self._synced_at = time.monotonic()
        self._full_due = None  # the first generation gets a full checkpoint: the log then follows it
        newest = Checkpoint._newest(self.path)
        self._sequence = newest[1]["sequence"] + 1 if newest else 0
        self._slot = 1 if newest and newest[0] == self.path else 0  # never overwrite the newest

    def on_generation(self, campaign: Campaign, record: GenerationRecord, batch: EvaluationBatch) -> None:
        now = time.monotonic()
        durable = now - self._synced_at >= self.sync_seconds
        log = self._log
        if self._full_due is None or (  # None: the log extends a full checkpoint of this session
            campaign.algorithm.generation % self.every == 0
            and (now >= self._full_due or log.entries >= self.MAX_LOGGED or log.size >= self.MAX_LOG_BYTES)
        ):
            self.save(campaign, durable)
        elif self.log and campaign.evaluator.problem.state() is None:
            self._append(campaign, batch, durable)
        elif self.log:  # a stateful problem's state is in no log entry (its update needs the batch): a full one
            self.save(campaign, durable)

    def _interval(self, save_seconds: float) -> float:
        """Seconds to the next full checkpoint: ``min_interval``, or more after one that took long."""
        if self.min_interval == 0:
            return 0.0  # asked for: a full checkpoint every due generation
        return max(self.min_interval, save_seconds / self.SNAPSHOT_SHARE)

    def on_end(self, campaign: Campaign, result: CampaignResult) -> None:
        try:
            if result.status != "interrupted":  # interrupted: the generation in flight is half done,
                self.save(campaign, durable=True)  # so the last complete checkpoint (or log entry) is kept
                self._log.clear()  # the final checkpoint holds it all: a finished run leaves no entries
        finally:
            self._files.close()
            self._log.close()

    def save(self, campaign: Campaign, durable: bool = True) -> None:
        """Write the state into the older of the two slots, in place (no rename, no new file); restart the log."""
        started = time.perf_counter()
        if durable and self.history is not None:
            self.history.sync()  # the rows this checkpoint needs are on disk before it is
        # copy=False: the state is encoded here and now, before the algorithm changes
        state = campaign.get_state(history=False, copy=False)
        spec = state["algorithm"].pop("spec", None)  # the same in every checkpoint: encoded once
        encoder = self._encoder
        if (
            encoder is None
            or encoder.constant["spec"] != spec
            or encoder.constant["fingerprint"] is not self.fingerprint
        ):
            self._encoder = RepeatedState({"fingerprint": self.fingerprint, "spec": spec})
        data = self._encoder.encode({"campaign": state, "sequence": self._sequence})
        try:
            self._files.write(self._slot, data, durable)
        except OSError as exc:
            raise RunFolderError(self._files.paths[self._slot], exc) from None
        self._log.restart()  # its entries extended the previous checkpoint; the next ones extend this one
        self._slot = 1 - self._slot
        self._sequence += 1
        now = time.monotonic()
        self._full_due = now + self._interval(time.perf_counter() - started)
        if durable:
            self._synced_at = now

    def _append(self, campaign: Campaign, batch: EvaluationBatch, durable: bool) -> None:
        """Log the generation that just ended: enough to replay it on the newest checkpoint without evaluating."""
        try:
            entry = encode_entry(
                after=self._sequence - 1,  # the full checkpoint this entry extends
                generation=campaign.algorithm.generation - 1,
                genomes=campaign.last_genomes,
                seed=campaign.evaluator.last_seed,
                fitness=batch.fitness,
                metrics=batch.metrics,
                elapsed=campaign.elapsed,
            )
        except (AttributeError, TypeError, ValueError, struct.error):
            # not a batch of genomes, an evaluator of its own making: a full checkpoint then
            self.save(campaign, durable)
            return
        if durable and self.history is not None:
            self.history.sync()
        try:
            self._log.append(entry, durable)
        except OSError as exc:
            raise RunFolderError(self._log.path, exc) from None
        if durable:
            self._synced_at = time.monotonic()

    @staticmethod
    def log_path(path: str | Path) -> Path:
        """The generation log beside a checkpoint: ``checkpoint.evo.log``."""
        path = Path(path)
        return path.with_name(path.name + LOG_SUFFIX)

    @staticmethod
    def slots(path: str | Path) -> tuple[Path, Path]:
        """The two files a checkpoint alternates between: ``checkpoint.evo`` and ``checkpoint.evo.b``."""
        path = Path(path)
        return path, path.with_name(path.name + SECOND_SLOT_SUFFIX)

    @staticmethod
    def find(path: str | Path) -> Path:
        """A path that exists when the run has a checkpoint (either slot)."""
        first, second = Checkpoint.slots(path)
        return second if not first.exists() and second.exists() else first

    @staticmethod
    def _newest(path: str | Path) -> tuple[Path, dict] | None:
        best = None
        for slot in Checkpoint.slots(path):
            if not slot.exists():
                continue
            try:
                content = decode_state(read_limited(slot, DATA_LIMIT, "resume"))
            except (ConfigError, StateFileError):
                continue
            if (
                isinstance(content, dict)
                and isinstance(content.get("campaign"), dict)
                and type(content.get("sequence")) is int
            ):
                if best is None or content["sequence"] > best[1]["sequence"]:
                    best = (slot, content)
        return best

    @staticmethod
    def load(path: str | Path) -> dict[str, Any]:
        """``{"campaign": state, "fingerprint": {...}, "log": [...]}`` of the newest whole slot; ValueError (one line) if none is.

        ``log`` holds the generation log's entries that extend this checkpoint,
        in order (see :meth:`Campaign.set_state <evoframework.campaign.Campaign.set_state>`).
        """
        newest = Checkpoint._newest(path)
        if newest is not None:
            content = newest[1]
            algorithm = content["campaign"].get("algorithm")
            if "spec" in content and isinstance(algorithm, dict):
                algorithm.setdefault("spec", content.pop("spec"))  # stored once beside the state, see save
            generation = algorithm.get("generation") if isinstance(algorithm, dict) else None
            content["log"] = CheckpointLog(Checkpoint.log_path(path)).read(content["sequence"], generation)
            return content
        first = Checkpoint.find(path)
        if not first.exists():
            raise ValueError(f"cannot read {first.name} (No such file or directory)")
        data = read_limited(first, DATA_LIMIT, "resume")  # a FIFO, a device, a huge file: one line
        try:
            decode_state(data)
        except StateFileError as exc:
            raise ValueError(f"{first.name}: {exc}") from None
        raise ValueError(f"{first.name} is not an evoframework checkpoint")


class _SlotFiles:
    """The two checkpoint slots as files open for writing, each rewritten from its start."""

    def __init__(self, paths: tuple[Path, Path]):
        self.paths = paths
        self._fds: list[int | None] = [None, None]
        self._sizes = [0, 0]

    def write(self, slot: int, data: bytes, durable: bool) -> None:
        fd = self._fds[slot]
        if fd is None:
            created = not self.paths[slot].exists()
            fd = os.open(self.paths[slot], os.O_WRONLY | os.O_CREAT, 0o666)
            self._fds[slot], self._sizes[slot] = fd, os.fstat(fd).st_size
            if created:
                fsync_folder(self.paths[slot].parent)
        written = os.pwrite(fd, data, 0)
        if written != len(data):  # the file-size limit or a full disk: the slot is torn, say so
            raise short_write(self.paths[slot], written)
        if len(data) < self._sizes[slot]:
            os.ftruncate(fd, len(data))  # bytes after the state would fail the checksum
        self._sizes[slot] = len(data)
        if durable:
            os.fsync(fd)

    def close(self) -> None:
        for slot, fd in enumerate(self._fds):
            if fd is not None:
                self._fds[slot] = None
                try:
                    os.close(fd)
                except OSError:
                    pass  # a write error was reported by the write


class RunFolderError(OSError):
    """A run-folder file could not be written (disk full, read-only folder): names the file."""

    def __init__(self, path: Path, cause: OSError):
        cause = diagnosed(path, cause)
        super().__init__(cause.errno, f"cannot write {path}: {cause.strerror}")
        self.path = path

    def __str__(self) -> str:
        return str(self.strerror)  # the line, without OSError's "[Errno 27]" in front


class RunOutputs(Hook):
    """At the end: ``best.yaml`` (ROS 2 parameters), ``result.json`` and ``fitness.png``."""

    def __init__(self, run_dir: str | Path, problem: Any, plot: bool = True, config: Any = None):
        self.run_dir = Path(run_dir)
        self.problem = problem
        # the run's top-level ``plot`` (false, or the figure settings) switches fitness.png off too
        self.plot = require_bool("plot", plot) and (config or {}).get("plot", True) is not False

    def on_end(self, campaign: Campaign, result: CampaignResult) -> None:
        if result.status == "interrupted":
            return  # no result for a run that has not ended; resume= finishes it
        if result.best_params:
            write_yaml(self.run_dir / "best.yaml", self.problem.parameters_document(result.best_params))
        write_json(self.run_dir / "result.json", result.to_dict())
        if self.plot and campaign.history:
            from evoframework.optional_outputs import optional
            from evoframework.plotting import plot_history

            optional(
                "fitness.png",
                lambda: plot_history(
                    campaign.history,
                    self.run_dir / "fitness.png",
                    sense=campaign.spec.sense,
                    metric=getattr(self.problem, "fitness_name", "fitness"),
                    unit=getattr(self.problem, "fitness_unit", ""),
                ),
            )


class GenerationLog(Hook):
    """One INFO line per generation on the ``evoframework.campaign`` logger (the run's log file)."""

    def __init__(self, logger: logging.Logger | None = None):
        self.log = logger or logging.getLogger("evoframework.campaign")
        self._seen: set[str] = set()

    def on_start(self, campaign: Campaign) -> None:
        self.log.info(
            "%s on %s: %d genes, generation %d of %d",
            campaign.algorithm.name,
            type(campaign.evaluator.problem).__name__,
            campaign.spec.dim,
            campaign.algorithm.generation,
            campaign.generations,
        )

    def on_generation(self, campaign: Campaign, record: GenerationRecord, batch: EvaluationBatch) -> None:
        self.log.info(
            "generation %d: %d evaluations, best %s, median %s, best so far %s, %d failed, %.0f evals/s",
            record.generation,
            record.evaluations,
            _fmt(record.best),
            _fmt(record.median),
            _fmt(record.best_so_far),
            record.failed,
            record.evaluations_per_second,
        )
        if record.extra:
            self.log.debug(
                "generation %d: %s", record.generation, ", ".join(f"{k}={v}" for k, v in record.extra.items())
            )
        self.log.debug("generation %d: fitness %s", record.generation, " ".join(_fmt(float(f)) for f in batch.fitness))
        for error in dict.fromkeys(batch.errors):
            # each distinct cause once on the console, repeats only in the file
            level = logging.INFO if error in self._seen else logging.WARNING
            self._seen.add(error)
            self.log.log(level, "generation %d: %s", record.generation, error)

    def on_end(self, campaign: Campaign, result: CampaignResult) -> None:
        self.log.info("stopped: %s", result.message)


class NoImprovementStop(Hook):
    """Early stopping: stop when best-so-far has not improved by ``min_delta`` for ``patience`` generations.

    ``patience=None`` keeps it off (the ``callbacks.early_stopping`` default).
    """

    def __init__(self, patience: int | None, min_delta: float = 0.0):
        from evoframework.errors import require_float, require_int

        self.patience = None if patience is None else require_int("patience", patience, minimum=1)
        self.min_delta = require_float("min_delta", min_delta, 0.0)

    def on_generation(self, campaign: Campaign, record: GenerationRecord, batch: EvaluationBatch) -> None:
        history = campaign.history
        if self.patience is None or len(history) <= self.patience:
            return
        cost = campaign.algorithm.to_cost
        before = cost([history[-1 - self.patience].best_so_far])[0]
        now = cost([record.best_so_far])[0]
        if not before - now > self.min_delta:
            campaign.request_stop(
                f"no improvement of best-so-far by more than {self.min_delta:g} in {self.patience} generations"
            )


class Progress(Hook):
    """Live terminal feedback: generation, solutions evaluated, best fitness, evaluations/s.

    The original platform's campaign-orchestrator feedback. Quiet when stderr is not a
    terminal (logs, CI), unless ``enabled=True`` forces it.
    """

    def __init__(self, enabled: bool | None = None, stream: IO[str] | None = None):
        self.stream = stream or sys.stderr
        self.enabled = self.stream.isatty() if enabled is None else enabled
        self._bar: Any = None

    def on_start(self, campaign: Campaign) -> None:
        if not self.enabled:
            return
        from tqdm.auto import tqdm  # a widget in notebooks, text on a terminal

        # a fixed layout: the bar has a fixed width and the numbers fixed fields, so the
        # line fits 80 columns and evals/s is never the part cut off
        self._bar = tqdm(
            total=campaign.generations,
            initial=campaign.algorithm.generation,
            desc=campaign.algorithm.name[:10],
            file=self.stream,
            ncols=progress_width(),
            bar_format="{desc} {n_fmt:>5}/{total_fmt:<5}|{bar:8}|{postfix}",  # tqdm puts ", " before the postfix
            postfix=self._postfix(None),
        )

    @staticmethod
    def _postfix(record: GenerationRecord | None) -> str:
        if record is None:
            return f"best {'-':>9}  evals {'-':>7}  {'-':>7} evals/s"
        return f"best {_fmt(record.best_so_far, 9)}  evals {_count(record.evaluations, 7)}  {_count(record.evaluations_per_second, 7)} evals/s"

    def on_generation(self, campaign: Campaign, record: GenerationRecord, batch: EvaluationBatch) -> None:
        if self._bar is None:
            return
        self._bar.set_postfix_str(self._postfix(record), refresh=False)
        self._bar.update(1)

    def on_end(self, campaign: Campaign, result: CampaignResult) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None


def progress_width(limit: int = 80) -> int:
    """The terminal's width, at most ``limit``; ``limit`` when it reports none (0 columns, a pipe)."""
    import shutil

    columns = shutil.get_terminal_size((limit, 24)).columns
    return limit if columns <= 0 else min(columns, limit)


def _fmt(x: float, width: int = 0) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return f"{'nan':>{width}}"
    text = f"{x:.6g}"
    if width and len(text) > width:
        text = f"{x:.{max(1, width - 6)}e}"
    return f"{text:>{width}}"


def _count(x: float, width: int) -> str:
    """A count in ``width`` characters: 12,345 then 1.2M."""
    if not math.isfinite(x):
        return f"{'inf':>{width}}"
    text = f"{x:,.0f}"
    for scale, suffix in ((1e9, "G"), (1e6, "M"), (1e3, "k")):
        if len(text) <= width:
            break
        text = f"{x / scale:.1f}{suffix}"
    return f"{text:>{width}}"


class FailureCauses(Hook):
    """Counts failed evaluations by cause over the session; one summary line at the end.

    Engines such as MuJoCo warn every substep of an unstable simulation; the
    problem turns each warning into that individual's failure cause
    (``EvaluationBatch.causes``), and this hook reports them once instead of
    the engine printing them by the thousand. The line is logged (a warning:
    the console and ``run.log``), not printed.
    """

    def __init__(self) -> None:
        self.counts: dict[str, int] = {}
        self.evaluations = 0

    def on_start(self, campaign: Campaign) -> None:
        self.counts, self.evaluations = {}, 0

    def on_generation(self, campaign: Campaign, record: GenerationRecord, batch: EvaluationBatch) -> None:
        self.evaluations += len(batch)
        for cause, n in batch.cause_counts().items():
            self.counts[cause] = self.counts.get(cause, 0) + n

    def summary(self) -> str | None:
        if not self.counts:
            return None
        failed = sum(self.counts.values())
        causes = ", ".join(f"{c} x{n}" for c, n in sorted(self.counts.items(), key=lambda kv: -kv[1]))
        return f"failed evaluations: {failed} of {self.evaluations} ({causes})"

    def on_end(self, campaign: Campaign, result: CampaignResult) -> None:
        line = self.summary()
        if line:  # a warning: on the console and in run.log
            log.warning(line)
