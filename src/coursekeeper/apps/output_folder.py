"""Result folders that never destroy what the program did not write.

Every command that writes files (``paper``, ``simulate``, ``manoeuvres``,
``campaign``) goes through :class:`OutputFolder`. Its rules, checked when it is
made, that is before any simulation runs:

* a missing folder is created (with any missing parents);
* an existing empty folder is used;
* an existing folder holding a previous output of the same command (recognised by
  the manifest :data:`MANIFEST_NAME` that the command wrote, and holding nothing
  but the files that manifest lists) is replaced only with ``overwrite=True``;
  a campaign resumes in its own folder (``resume=True``);
* anything else is refused with one line (:class:`~coursekeeper.validation.InputError`):
  an empty name, a file, a symbolic link, a non-empty foreign folder, the current
  folder or any folder above it, the home folder or any folder above it, a
  repository (a folder holding ``.git``), a folder holding files the command did
  not write, and a destination whose parent cannot be written.

Files are written into a staging folder beside the destination, which replaces the
destination in one rename when everything is written (:meth:`OutputFolder.commit`);
on any failure the staging folder, and the parents the folder made, are removed
(:meth:`OutputFolder.abort`). A replaced previous output is deleted file by file, by
its manifest: a foreign file that appears there meanwhile survives. A campaign
writes in place (its chunks are its progress), with the manifest written first.

Permissions are the user's ordinary ones: folders ``0o777`` and files ``0o666``
less the umask (``tempfile`` alone would make them private).
"""

from __future__ import annotations

import fnmatch
import json
import os
import shutil
import tempfile
from pathlib import Path

from coursekeeper import __version__
from coursekeeper.validation import InputError

MANIFEST_NAME = ".coursekeeper-output.json"
"""The manifest a command writes into its output folder: command, version, files."""


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def ordinary_mode(path, *, folder: bool) -> None:
    """Give ``path`` the permissions of a file or folder made under the user's umask.

    Parameters
    ----------
    path : str or Path
        File or folder.
    folder : bool
        Whether it is a folder (mode 0o777 less the umask, else 0o666 less the umask).
    """
    os.chmod(path, (0o777 if folder else 0o666) & ~_umask())


def read_manifest(folder) -> dict | None:
    """The manifest of ``folder`` if it holds a valid one, else None (never raises).

    Parameters
    ----------
    folder : str or Path
        The output folder.
    """
    path = Path(folder) / MANIFEST_NAME
    try:
        if not path.is_file() or path.stat().st_size > 10 << 20:
            return None
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if (not isinstance(data, dict) or data.get("tool") != "coursekeeper"
            or not isinstance(data.get("command"), str)
            or not isinstance(data.get("files"), list)
            or not isinstance(data.get("patterns", []), list)
            or not all(_safe_relative(f) for f in data["files"])
            or not all(_safe_relative(p) for p in data.get("patterns", []))):
        return None  # a manifest naming anything outside its folder is no manifest
    return data


def _safe_relative(rel) -> bool:
    """``rel`` is a plain relative POSIX path below a folder (no ``..``, no root)."""
    if not isinstance(rel, str) or not rel or "\\" in rel or "\x00" in rel:
        return False
    parts = rel.split("/")
    return not rel.startswith("/") and all(part not in ("", ".", "..") for part in parts)


def _matches(rel: str, pattern: str) -> bool:
    """``rel`` matches ``pattern`` component by component (``*`` never crosses ``/``)."""
    a, b = rel.split("/"), pattern.split("/")
    return len(a) == len(b) and all(fnmatch.fnmatchcase(x, y) for x, y in zip(a, b, strict=True))


def owned_entries(folder, manifest: dict) -> tuple[list[str], list[str]]:
    """The files and folders of ``folder`` that its manifest accounts for.

    A file is owned if the manifest lists it or one of its patterns matches it (path
    component by component) and it is a regular file, not a link; a folder is owned if
    it is a parent of a listed file or pattern. Everything else is foreign.

    Parameters
    ----------
    folder : str or Path
        The output folder.
    manifest : dict
        Its manifest (:func:`read_manifest`).

    Returns
    -------
    files, folders : list of str
        Relative POSIX paths, deepest folders first.
    """
    folder = Path(folder)
    listed = set(manifest["files"]) | {MANIFEST_NAME}
    patterns = manifest.get("patterns", [])
    parents = {"/".join(e.split("/")[:i]) for e in [*listed, *patterns]
               for i in range(1, e.count("/") + 1)}
    files, folders = [], []
    for rel in _contents(folder):
        path = folder / rel
        if path.is_symlink():
            continue
        if path.is_file() and (rel in listed or any(_matches(rel, q) for q in patterns)):
            files.append(rel)
        elif path.is_dir() and rel in parents:
            folders.append(rel)
    folders.sort(key=lambda r: r.count("/"), reverse=True)
    return files, folders


def write_manifest(folder, command: str, *, patterns=(), files=None) -> None:
    """Write the manifest of ``folder``: its command and the files it wrote.

    Parameters
    ----------
    folder : str or Path
        The output folder.
    command : str
        The command that wrote it (``"paper"``, ``"simulate"`` ...).
    patterns : iterable of str, optional
        :mod:`fnmatch` patterns (per path component) of further files the command owns
        (files it may add later, as a resumable campaign does).
    files : iterable of str, optional
        The files it wrote (relative POSIX paths); default every file now in ``folder``
        (right for a staging folder, which holds nothing else).
    """
    folder = Path(folder)
    if files is None:
        files = (p.relative_to(folder).as_posix() for p in folder.rglob("*")
                 if p.is_file() and not p.is_symlink() and p.name != MANIFEST_NAME)
    files = sorted(set(files) - {MANIFEST_NAME})
    doc = {"tool": "coursekeeper", "version": __version__, "command": command,
           "files": files, "patterns": list(patterns)}
    tmp = folder / f".{MANIFEST_NAME}.tmp"
    tmp.write_text(json.dumps(doc, indent=1) + "\n", encoding="utf-8")
    os.replace(tmp, folder / MANIFEST_NAME)


def _contents(folder: Path) -> list[str]:
    """Relative POSIX paths of every file, link and folder below ``folder``."""
    return sorted(p.relative_to(folder).as_posix() for p in folder.rglob("*"))


def foreign_entries(folder, manifest: dict) -> list[str]:
    """Entries of ``folder`` that its manifest does not account for (files not written by
    the command, links, folders that hold none of its files).

    Parameters
    ----------
    folder : str or Path
        The output folder.
    manifest : dict
        Its manifest (:func:`read_manifest`).
    """
    files, folders = owned_entries(folder, manifest)
    owned = set(files) | set(folders)
    return [rel for rel in _contents(Path(folder)) if rel not in owned]


def _inside(path: str, ancestor: str) -> bool:
    """``path`` is ``ancestor`` or lies below it."""
    try:
        return os.path.commonpath([path, ancestor]) == ancestor
    except ValueError:
        return False


def _protected(path: str) -> str | None:
    """Why ``path`` (absolute, normalised) may never be an output folder, or None.

    Compared as real paths (links resolved), so a link to the current folder is it.
    """
    real = os.path.realpath(path)
    here = os.path.realpath(os.getcwd())
    if _inside(here, real) or _inside(os.path.abspath(os.getcwd()), path):
        return "is the current folder or one above it"
    home = os.path.expanduser("~")
    if home and home != "~" and (_inside(os.path.realpath(home), real)
                                 or _inside(os.path.abspath(home), path)):
        return "is the home folder or one above it"
    if os.path.lexists(os.path.join(path, ".git")):
        return "is a repository (it holds .git)"
    return None


def _delete_owned(folder: Path, manifest: dict, keep_manifest: bool = False) -> None:
    """Delete the files and then the emptied folders that ``manifest`` owns in ``folder``."""
    real = os.path.realpath(folder)
    files, folders = owned_entries(folder, manifest)
    for rel in files:
        target = folder / rel
        if keep_manifest and rel == MANIFEST_NAME:
            continue
        if _inside(os.path.realpath(target), real) and not target.is_symlink():
            target.unlink()
    for rel in folders:
        try:
            (folder / rel).rmdir()
        except OSError:
            pass  # something foreign is in it: it stays


def _list(names: list[str], limit: int = 3) -> str:
    shown = ", ".join(names[:limit])
    return shown + (f" and {len(names) - limit} more" if len(names) > limit else "")


class OutputFolder:
    """The destination of one command's files, checked before any work starts.

    Parameters
    ----------
    path : str or path-like
        The destination folder.
    command : str
        The command writing it (``"paper"``, ``"simulate"``, ...): recorded in the
        manifest; a folder of another command's output is never replaced.
    overwrite : bool
        Replace a previous output of the same command.
    resume : bool
        Write in place into a previous output of the same command (campaigns);
        nothing is staged and nothing is replaced.
    option : str
        How the user named the destination, for messages (``"--out"``).
    patterns : sequence of str
        Shell patterns of files the command writes besides those it lists (a
        campaign's chunks), recorded in the manifest.

    Raises
    ------
    InputError
        If the destination is refused (see the module docstring), naming it.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> root = pathlib.Path(tempfile.mkdtemp())
    >>> with OutputFolder(root / "results", "simulate") as staging:
    ...     _ = (staging / "table1.md").write_text("| a |\\n")
    >>> sorted(p.name for p in (root / "results").iterdir())
    ['.coursekeeper-output.json', 'table1.md']
    """

    def __init__(self, path, command: str, *, overwrite: bool = False, resume: bool = False,
                 option: str = "--out", patterns=()):
        text = os.fspath(path) if isinstance(path, os.PathLike) else path
        if not isinstance(text, str) or not text.strip():
            raise InputError(f"{option} must name a folder, got {path!r}")
        if "\x00" in text:
            raise InputError(f"{option} must not contain a NUL character, got {path!r}")
        self.command, self.option, self.patterns = command, option, tuple(patterns)
        self.overwrite, self.resume = bool(overwrite), bool(resume)
        self.path = Path(os.path.abspath(text))
        self._made_parents: list[Path] = []
        self.staging: Path | None = None
        self.previous = self._check()
        self._prepare()

    # -- checks ------------------------------------------------------------------------------
    def _refuse(self, why: str) -> InputError:
        return InputError(f"{self.option} {str(self.path)!r} {why}")

    def _check(self) -> dict | None:
        """Refuse a destination the command may not write; return its manifest if any."""
        why = _protected(str(self.path))
        if why:
            raise self._refuse(f"{why}: choose a new or empty folder for the results")
        if os.path.islink(self.path):
            raise self._refuse("is a symbolic link: give the folder itself")
        if not os.path.lexists(self.path):
            return None
        if not self.path.is_dir():
            raise self._refuse("exists and is not a folder: choose another name")
        try:
            entries = _contents(self.path)
        except OSError as exc:
            raise self._refuse(f"cannot be read ({exc.strerror or exc})") from None
        if not entries:
            return None
        manifest = read_manifest(self.path)
        if manifest is None:
            raise self._refuse(f"is not empty ({_list(entries)}) and holds no coursekeeper "
                               f"output: choose a new or empty folder")
        if manifest["command"] != self.command:
            raise self._refuse(f"holds the output of 'coursekeeper {manifest['command']}', "
                               f"not of '{self.command}': choose another folder")
        foreign = foreign_entries(self.path, manifest)
        if foreign:
            raise self._refuse(f"holds files coursekeeper did not write ({_list(foreign)}): "
                               f"choose another folder")
        if not (self.overwrite or self.resume):
            raise self._refuse(f"holds a previous 'coursekeeper {self.command}' output: add "
                               f"--overwrite to replace it, or choose another folder")
        return manifest

    def _prepare(self) -> None:
        """Make missing parents and the staging folder: proves the destination writable."""
        parent = self.path.parent
        missing = []
        while not os.path.lexists(parent):
            missing.append(parent)
            parent = parent.parent
        if not parent.is_dir():
            raise self._refuse(f"cannot be made: {str(parent)!r} is not a folder")
        try:
            for folder in reversed(missing):
                folder.mkdir()
                self._made_parents.append(folder)
            if self.resume:
                if not self.path.exists():
                    self.path.mkdir()
                    self._made_parents.append(self.path)
                probe = tempfile.mkdtemp(prefix=".write-check-", dir=self.path)
                os.rmdir(probe)
                if self.previous is None:  # ours from now on, recognisable if interrupted
                    write_manifest(self.path, self.command, patterns=self.patterns)
                return
            self.staging = Path(tempfile.mkdtemp(prefix=f".{self.path.name}.tmp-",
                                                 dir=self.path.parent))
            ordinary_mode(self.staging, folder=True)
        except OSError as exc:
            self._remove_parents()
            raise self._refuse(f"cannot be written ({exc.strerror or exc})") from None

    # -- outcome -----------------------------------------------------------------------------
    def commit(self) -> Path:
        """Put the staged files in place (one rename) and write the manifest."""
        if self.resume:  # list only what is the command's own: never adopt a user's file
            manifest = read_manifest(self.path) or {"files": [], "patterns": self.patterns}
            write_manifest(self.path, self.command, patterns=self.patterns,
                           files=owned_entries(self.path, manifest)[0])
            return self.path
        write_manifest(self.staging, self.command, patterns=self.patterns)
        if os.path.lexists(self.path):
            try:
                now = self._check()  # the destination may have changed while we ran
            except InputError as exc:
                raise InputError(f"{exc} (it changed during the run; the results are in "
                                 f"{str(self.staging)!r})") from None
            if now is None and not any(self.path.iterdir()):
                os.replace(self.staging, self.path)  # onto an empty folder
            else:
                self._replace_previous(now)
        else:
            os.replace(self.staging, self.path)
        self.staging = None
        self._made_parents.clear()
        return self.path

    def _replace_previous(self, manifest: dict) -> None:
        hold = Path(tempfile.mkdtemp(prefix=f".{self.path.name}.old-", dir=self.path.parent))
        os.replace(self.path, hold / "previous")
        os.replace(self.staging, self.path)
        old = hold / "previous"
        _delete_owned(old, manifest)
        for folder in (old, hold):
            try:
                folder.rmdir()
            except OSError:
                return

    def clear(self) -> None:
        """Delete the command's own files from a resumed folder (campaigns started over).

        Only files that the manifest lists or its patterns match are deleted; the
        manifest is then rewritten.
        """
        if not self.resume:
            raise RuntimeError("clear() is for folders written in place (resume=True)")
        manifest = read_manifest(self.path) or {"files": [], "patterns": []}
        _delete_owned(self.path, manifest, keep_manifest=True)
        write_manifest(self.path, self.command, patterns=self.patterns, files=())

    def abort(self) -> None:
        """Remove the staging folder and the parents this folder made."""
        if self.staging is not None:
            shutil.rmtree(self.staging, ignore_errors=True)
            self.staging = None
        self._remove_parents()

    def _remove_parents(self) -> None:
        for folder in reversed(self._made_parents):
            try:
                folder.rmdir()  # only if still empty
            except OSError:
                break
        self._made_parents.clear()

    def __enter__(self) -> Path:
        return self.path if self.resume else self.staging

    def __exit__(self, kind, exc, tb) -> None:
        if kind is None:
            self.commit()
        elif not self.resume:
            self.abort()


def first_line(path) -> str:
    """The first line of a file (at most 4 kB of it), decoded leniently; '' if unreadable.

    Parameters
    ----------
    path : str or Path
        The file.
    """
    try:
        with open(path, "rb") as fh:
            return fh.readline(4096).decode("utf-8", "replace").rstrip("\r\n")
    except OSError:
        return ""


IDENTIFY_HEADER = "# eq 9 identified by coursekeeper identify"
"""How the configuration ``identify --out`` writes begins."""

VOYAGE_LOG_HEADER = "t_s,psi_deg,r_deg_s,delta_deg,order_deg"
"""The header line of ``autopilot --log``."""


def is_bem_table(path) -> bool:
    """True if ``path`` is an excitation table ``coursekeeper hydro`` wrote (a JSON object
    with its keys and capytaine's version in its ``meta``).

    Parameters
    ----------
    path : str or Path
        The file.
    """
    try:
        if Path(path).stat().st_size > 1 << 30:
            return False
        doc = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    return (isinstance(doc, dict) and {"amp", "phase", "axes", "dof_order"} <= set(doc)
            and isinstance(doc.get("meta"), dict) and "capytaine" in doc["meta"])


def check_output_file(path, option: str, *, overwrite: bool, written_by, what: str) -> Path:
    """Check a single-file output before any work: refused if it exists, unless
    ``overwrite`` and the file is one this program wrote (``written_by(path)``).

    A user's file of the same name (a script, a CSV of their own) is never replaced: it
    is refused with one line, as a folder holding foreign files is.

    Parameters
    ----------
    path : str or Path
        The file.
    option : str
        The option naming it, for the message (``"--out"``, ``"--log"``).
    overwrite : bool
        Replace a previous output.
    written_by : callable
        ``path -> bool``: whether an existing file is a previous output.
    what : str
        What a previous output is, for the message (``"an identify configuration"``).

    Returns
    -------
    Path
    """
    p = Path(path)
    name = os.fspath(path)
    if not name.strip():
        raise InputError(f"{option} must name a file, got {name!r}")
    if p.is_dir() or p.is_symlink():
        raise InputError(f"{option} {name!r} is a folder or a link, not a file")
    if p.exists():
        if not overwrite:
            raise InputError(f"{option} {name!r} exists; pass --overwrite to replace it")
        if not written_by(p):
            raise InputError(f"{option} {name!r} is not {what} (coursekeeper did not write "
                             f"it): --overwrite replaces only its own output; the file is kept")
    return p


__all__ = ["IDENTIFY_HEADER", "MANIFEST_NAME", "VOYAGE_LOG_HEADER", "OutputFolder",
           "check_output_file", "first_line", "foreign_entries", "is_bem_table",
           "ordinary_mode", "owned_entries", "read_manifest", "write_manifest"]
