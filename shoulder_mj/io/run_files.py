"""All-or-nothing outputs of a command (docs/errors.md): every output path is checked before the
run, the run writes into a hidden staging folder beside its target, and only a run that
finishes is moved into place, file by file with an atomic rename. A failed or interrupted run
leaves the earlier result byte-identical and no new file.

An output folder gets RUN_MANIFEST, the list of the files this run wrote; files that the
previous manifest lists and this run did not write (stale results of other options) are
removed. Files the manifest does not list (the user's own) are never touched.
"""

from __future__ import annotations

import io
import json
import os
import shutil
import signal
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from shoulder_mj.errors import InvalidParameterError

RUN_MANIFEST = "shoulder_mj_run.json"
STAGING_PREFIX = ".shoulder_mj_staging-"


@dataclass(frozen=True)
class Output:
    """One output of a command: option (e.g. "--out"), path as given, kind "folder" or "file"."""

    option: str
    path: Path
    kind: str


def _existing_ancestor(output: Output) -> Path:
    """The nearest folder above (or at, for a folder output) `path` that exists; every other
    component must be a folder or missing. Errors name the option and the path."""
    path = output.path
    if str(path) in ("", "."):
        if output.kind == "file":
            raise InvalidParameterError(f"{output.option} {str(path)!r}: need a file name")
        return Path(".")
    if path.exists():
        if output.kind == "folder" and not path.is_dir():
            raise InvalidParameterError(f"{output.option} {path}: is a file; give a folder")
        if output.kind == "file" and path.is_dir():
            raise InvalidParameterError(f"{output.option} {path}: is a folder; give a file name")
    ancestor = path.parent
    while not ancestor.exists():
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise InvalidParameterError(f"{output.option} {path}: {ancestor} is a file, not a folder")
    return ancestor


def _manifest_files(folder: Path) -> list[str]:
    try:
        files = json.loads((folder / RUN_MANIFEST).read_text(encoding="utf-8"))["files"]
    except (OSError, ValueError, KeyError, TypeError):
        return []
    return [f for f in files if isinstance(f, str)]


class StagedRun:
    """The staging folders of a command's outputs; `staged(output)` is the path the command
    writes to instead, `commit()` moves the finished files into place, `discard()` removes
    the staging folders. Creating it checks every output path (one error naming it)."""

    def __init__(self, outputs: list[Output], command: list[str]):
        self.outputs = outputs
        self.command = command
        self.ancestors = [_existing_ancestor(o) for o in outputs]
        self.staging: list[Path] = []
        try:
            for k, ancestor in enumerate(self.ancestors):
                folder = ancestor / f"{STAGING_PREFIX}{os.getpid()}-{k}"
                try:
                    shutil.rmtree(folder, ignore_errors=True)
                    folder.mkdir()
                except OSError as exc:
                    raise InvalidParameterError(f"{outputs[k].option} {outputs[k].path}: "
                                                f"cannot write in {ancestor}: {exc.strerror}"
                                                ) from None
                self.staging.append(folder)
        except BaseException:  # a bad path, or Ctrl-C before the caller holds the run
            self.discard()
            raise

    def staged(self, k: int) -> Path:
        """Where output k is written during the run."""
        return self.staging[k] / os.path.relpath(self.outputs[k].path, self.ancestors[k])

    def final_text(self, text: str) -> str:
        """`text` with staged paths replaced by the final ones (for messages naming files)."""
        for staging, ancestor in zip(self.staging, self.ancestors):
            text = text.replace(f"{staging.resolve()}{os.sep}", f"{ancestor.resolve()}{os.sep}")
            text = text.replace(f"{staging}{os.sep}",
                                "" if ancestor == Path(".") else f"{ancestor}{os.sep}")
        return text

    def commit(self) -> None:
        """Move every staged file into place (Ctrl-C deferred until done), write the manifest
        of each output folder and remove the files its previous manifest listed that this
        run did not write."""
        with _deferred_interrupt():
            for k, output in enumerate(self.outputs):
                staging, ancestor = self.staging[k], self.ancestors[k]
                written = sorted(p for p in staging.rglob("*") if p.is_file())
                for source in written:
                    target = ancestor / source.relative_to(staging)
                    target.parent.mkdir(parents=True, exist_ok=True)
                    os.replace(source, target)
                if output.kind == "folder":
                    self._write_manifest(output.path, staging / os.path.relpath(
                        output.path, ancestor), written)
            self.discard()

    def _write_manifest(self, folder: Path, staged_folder: Path, written: list[Path]) -> None:
        files = sorted(str(p.relative_to(staged_folder)) for p in written
                       if p.is_relative_to(staged_folder))
        folder.mkdir(parents=True, exist_ok=True)
        for stale in set(_manifest_files(folder)) - set(files):
            target = folder / stale
            if ".." not in Path(stale).parts and target.is_file():
                target.unlink()
        text = json.dumps({"command": self.command, "files": files}, indent=1) + "\n"
        temporary = folder / f"{STAGING_PREFIX}{os.getpid()}-{RUN_MANIFEST}"
        temporary.write_text(text, encoding="utf-8")
        os.replace(temporary, folder / RUN_MANIFEST)

    def discard(self) -> None:
        """Remove the staging folders (the targets are untouched); a Ctrl-C meanwhile (a
        second one, say, after the one that stopped the run) is raised after them."""
        with _deferred_interrupt():
            for folder in self.staging:
                shutil.rmtree(folder, ignore_errors=True)


class PathRewriter(io.TextIOBase):
    """A text stream passing what it is given to `stream` with staged paths made final."""

    def __init__(self, stream, run: StagedRun):
        self.stream, self.run = stream, run

    def write(self, text: str) -> int:
        self.stream.write(self.run.final_text(text))
        return len(text)

    def flush(self) -> None:
        self.stream.flush()

    def isatty(self) -> bool:
        return self.stream.isatty()


@contextmanager
def _deferred_interrupt() -> Iterator[None]:
    """Ctrl-C during the block goes to the handler in place before it once the block is done
    (renames are not cut in half): Python's raises KeyboardInterrupt, the command's ignores the
    Ctrl-Cs after the first (cli.main)."""
    received = []
    try:
        previous = signal.signal(signal.SIGINT, lambda *_: received.append(True))
    except ValueError:  # not the main thread: nothing to defer
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
    if received:
        if callable(previous):
            previous(signal.SIGINT, None)
        elif previous != signal.SIG_IGN:
            raise KeyboardInterrupt
