"""Writing results safely: atomic files, a manifest, and no deletions.

:class:`OutputDir` is what ``ltlsyn solve --out DIR`` writes through:

- every file is written to a temporary file in the same directory and then
  renamed over its final name (``os.replace``), so a reader never sees a
  half-written file, and an interrupted run leaves the previous version intact;
- a manifest (``.ltlsyn-manifest.json``) lists the files ltlsyn wrote there;
- files ltlsyn did not write are never deleted or overwritten, and a directory
  that already holds such files is refused unless ``force=True`` (then ltlsyn
  writes its own files beside them, still deleting nothing).
"""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Callable
from pathlib import Path

from ltlsyn.exceptions import OutputError

__all__ = ["OutputDir", "MANIFEST"]

MANIFEST = ".ltlsyn-manifest.json"


def _umask() -> int:
    """The process's umask (read by setting it and putting it back)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _atomic(path: Path, write: Callable[[Path], object]) -> None:
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        write(tmp_path)
        os.chmod(tmp_path, 0o666 & ~_umask())  # mkstemp makes 0600; a results file is shared
        os.replace(tmp_path, path)
    except BaseException:
        tmp_path.unlink(missing_ok=True)
        raise


class OutputDir:
    """A results directory that ltlsyn writes atomically and never cleans.

    Parameters
    ----------
    path : str or Path
        The directory; created (with parents) if missing.
    force : bool
        Write even if the directory holds files ltlsyn did not write there.

    Raises
    ------
    OutputError
        The path is a file, cannot be created, or holds foreign files and
        ``force`` is false.

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as d:
    ...     out = OutputDir(d)
    ...     _ = out.write_text("report.json", "{}")
    ...     sorted(p.name for p in Path(d).iterdir())
    ['.ltlsyn-manifest.json', 'report.json']
    """

    def __init__(self, path: str | Path, *, force: bool = False):
        self.path = Path(path)
        if self.path.exists() and not self.path.is_dir():
            raise OutputError(f"--out {self.path}: is a file, not a directory; pick a directory")
        try:
            self.path.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise OutputError(f"--out {self.path}: cannot create it ({exc.strerror})") from None
        self._written = set(self._read_manifest())
        foreign = sorted(
            p.name
            for p in self.path.iterdir()
            if p.name != MANIFEST and p.name not in self._written
        )
        if foreign and not force:
            shown = ", ".join(foreign[:5]) + (" …" if len(foreign) > 5 else "")
            raise OutputError(
                f"--out {self.path}: holds files ltlsyn did not write ({shown}); "
                "choose an empty or new directory, or pass --force to write beside them "
                "(nothing is ever deleted)"
            )

    def _read_manifest(self) -> list[str]:
        path = self.path / MANIFEST
        if not path.exists():
            return []
        try:
            data = json.loads(path.read_text())
            files = data["files"]
            if not all(isinstance(f, str) for f in files):
                raise ValueError
            return list(files)
        except (OSError, ValueError, KeyError, TypeError):
            raise OutputError(
                f"--out {self.path}: its {MANIFEST} is unreadable; "
                "remove it or pick another directory"
            ) from None

    def _check_name(self, name: str) -> Path:
        target = self.path / name
        if Path(name).name != name or name in ("", ".", "..", MANIFEST):
            raise OutputError(f"output name {name!r} must be a plain file name")
        if target.exists() and name not in self._written:
            raise OutputError(
                f"--out {self.path}: {name} exists and was not written by ltlsyn; "
                "it is left untouched — choose another directory"
            )
        return target

    def write_with(self, name: str, write: Callable[[Path], object]) -> Path:
        """Write ``name`` by calling ``write(tmp_path)`` and renaming the result into place."""
        target = self._check_name(name)
        _atomic(target, write)
        if name not in self._written:
            self._written.add(name)
            manifest = json.dumps({"files": sorted(self._written)}, indent=1)
            _atomic(self.path / MANIFEST, lambda p: p.write_text(manifest))
        return target

    def write_text(self, name: str, text: str) -> Path:
        """Write a text file atomically."""
        return self.write_with(name, lambda p: p.write_text(text, encoding="utf-8"))

    def write_bytes(self, name: str, data: bytes) -> Path:
        """Write a binary file atomically."""
        return self.write_with(name, lambda p: p.write_bytes(data))

    @property
    def written(self) -> frozenset[str]:
        """Names of the files ltlsyn wrote in this directory (this run and earlier)."""
        return frozenset(self._written)
