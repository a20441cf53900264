"""What the single-user server of ``frb ui`` holds between callbacks (`UiState`). Every field
is declared here; the class has ``__slots__``, so a callback cannot attach a new attribute."""
from __future__ import annotations

import threading
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from frbenv.model.design import Design, load_design
from frbenv.ui.jobs import JobManager

__all__ = ["UiState"]


@dataclass(slots=True, eq=False)
class UiState:
    """The design (text, object, file), the store, the work folder, the job manager, the jobs each
    tab follows and the results shown in the page. Build it with `open`."""

    design_path: str | None               # the design file the editor saves to by default (None: the baseline)
    design: Design
    toml_text: str
    store_path: str
    work: Path                            # run-up NPZ files, exports, uploads, edits
    jobs: JobManager
    design_dir: Path | None = None        # folder of the design opened on the command line (writable)
    lock: Any = field(default_factory=threading.RLock)
    version: int = 0                      # bumped when the design changes
    store: Any = None                     # the server's reading EvaluationStore (opened on first use)
    pending_overwrite: str | None = None  # the existing file a "save as" asked to overwrite (confirmed next)
    # the job each tab follows (ids of self.jobs)
    campbell_job: str | None = None
    map_job: str | None = None
    nl_job: str | None = None
    compare_job: str | None = None
    resume_job: str | None = None
    run_jobs: list[str] = field(default_factory=list)   # run-ups and probe records, in order
    # results shown in the page
    map: dict | None = None               # last linear map shown
    map_dir: Path | None = None
    picked: dict | None = None            # last clicked map cell {x_name, y_name, x, y}
    runs: dict[str, dict] = field(default_factory=dict)  # label -> run-up or record view (tasks._report)
    rendered: set[str] = field(default_factory=set)      # job ids whose results the page has taken
    nonlinear_map: dict | None = None
    bifurcation: dict | None = None

    @classmethod
    def open(cls, design_path: str | None, store_path: str, work_dir: str, workers: int = 2) -> "UiState":
        """Load the design (None: the baseline), create the work folder and start the job manager."""
        from frbenv.ui import tasks
        design = load_design(design_path)
        text = Path(design_path).read_text(encoding="utf-8") if design_path else design.to_toml()
        work = Path(work_dir).resolve()
        work.mkdir(parents=True, exist_ok=True)
        return cls(design_path=design_path, design=design, toml_text=text, store_path=store_path, work=work,
                   jobs=JobManager(workers, initializer=tasks.init_worker),
                   design_dir=Path(design_path).resolve().parent if design_path else None)

    def set_design(self, design: Design, text: str) -> None:
        with self.lock:
            self.design, self.toml_text = design, text
            self.version += 1

    def folder(self, *parts: str) -> Path:
        """``work/part/...`` (created); a part that is empty, '.', '..' or holds a separator is refused."""
        from frbenv.model.errors import InputError
        for part in parts:
            text = str(part)
            if text in ("", ".", "..") or "/" in text or "\\" in text or "\x00" in text:
                raise InputError(f"not a folder name inside the work folder: {text!r}")
        p = self.work.joinpath(*parts)
        p.mkdir(parents=True, exist_ok=True)
        return p

    def reader(self):
        """The server's reading connection to the store (opened once)."""
        with self.lock:
            if self.store is None:
                from frbenv.infra.store import EvaluationStore
                self.store = EvaluationStore(self.store_path)
            return self.store

    def take(self, job_id: str | None):
        """The job if it ended and its result was not taken yet (then marks it taken)."""
        if not job_id:
            return None
        job = self.jobs.get(job_id)
        if job is None or job.state not in ("done", "failed", "cancelled"):
            return None
        with self.lock:
            if job_id in self.rendered:
                return None
            self.rendered.add(job_id)
        return job
