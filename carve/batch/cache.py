"""Verdicts kept by the content of everything they depend on (``carve verify --cache DIR``).

A result is found again only when all of these are byte for byte the same: carve itself
(its version and every file of the installed package, so a changed carve never reuses an
old verdict), the tree and every file it includes, the properties file, every contracts
file they read (includes and ``carve:`` files too), the paths they were named by (they
appear in the reports), and the settings a verdict depends on (engine, tick mode, period,
semantics, scripting enums). The tree's lints are kept too. Only definite verdicts are kept (PROVED, VIOLATED and a
reachable property's REACHABLE and UNREACHABLE), with their counterexample or witness:
a HOLDS UP TO or an UNKNOWN may be decided with more time or on a faster machine, so it
is checked again. The time limit is not part of the key, for the same reason.

The directory holds one folder per key with a JSON file per property (and its trace as
JSON lines). Files are written under a temporary name and renamed, so CI machines that
share a cache never read half a file; a file that cannot be read counts as a miss.
"""

from __future__ import annotations

import hashlib
import json
import os
import sys
import tempfile
from dataclasses import dataclass, replace
from functools import cache
from pathlib import Path
from typing import Callable, Iterable, Mapping, Sequence

import carve
from carve.check.verdict import CheckResult, Verdict
from carve.check.lints import Lint
from carve.errors import CarveError, SourceLocation
from carve.model.properties import Property
from carve.runtime.trace import read_jsonl, write_jsonl

#: Bump when the layout of a cached result changes.
_FORMAT = 1
_KEPT = (Verdict.PROVED, Verdict.VIOLATED)
#: The file of a tree's lints in its key's folder (property files are named by digests).
_LINTS = "lints.json"
#: What a result found in the cache shows instead of the engine that decided it now.
CACHED = "cached"


@dataclass(frozen=True)
class CacheKey:
    """The digest of a tree's verification inputs; ``text`` names its folder."""

    text: str


@cache
def carve_digest() -> str:
    """The digest of the installed carve: its version and every file of the package."""
    root = Path(carve.__file__).parent
    digest = hashlib.sha256(f"carve {carve.__version__} format {_FORMAT}".encode())
    for path in sorted(root.rglob("*")):
        if path.is_file() and "__pycache__" not in path.parts and path.suffix not in (".pyc", ".pyo"):
            digest.update(str(path.relative_to(root)).encode() + b"\0")
            digest.update(hashlib.sha256(path.read_bytes()).digest())
    return digest.hexdigest()


def key(files: Iterable[str], settings: Mapping[str, object]) -> CacheKey:
    """The key of a verification that reads ``files`` (as named) under ``settings``."""
    digest = hashlib.sha256(carve_digest().encode())
    for name in sorted(set(files)):
        digest.update(name.encode() + b"\0")
        digest.update(hashlib.sha256(Path(name).read_bytes()).digest())
    digest.update(json.dumps(dict(settings), sort_keys=True, default=str).encode())
    return CacheKey(digest.hexdigest())


class ResultCache:
    """Definite verdicts under ``directory`` (created on first use)."""

    def __init__(self, directory: str | os.PathLike[str]) -> None:
        self.directory = Path(directory)
        if self.directory.exists() and not self.directory.is_dir():
            raise CarveError(f"--cache '{directory}' is a file, not a directory",
                             expected="a directory (it is created when missing)", found=str(directory))

    def _folder(self, entry: CacheKey) -> Path:
        return self.directory / entry.text[:2] / entry.text

    @staticmethod
    def _stem(prop: Property) -> str:
        return hashlib.sha256(prop.name.encode()).hexdigest()[:24]

    def load(self, entry: CacheKey, props: Sequence[Property]) -> dict[str, CheckResult]:
        """The cached results of ``props`` under ``entry``, by property name (misses left out)."""
        found: dict[str, CheckResult] = {}
        folder = self._folder(entry)
        if not folder.is_dir():
            return found
        for prop in props:
            result = self._load_one(folder / self._stem(prop), prop)
            if result is not None:
                found[prop.name] = result
        return found

    def _load_one(self, stem: Path, prop: Property) -> CheckResult | None:
        try:
            record = json.loads(stem.with_suffix(".json").read_text(encoding="utf-8"))
            if record.get("property") != prop.name:
                return None
            trace = None
            if record.get("trace"):
                trace = read_jsonl(stem.with_suffix(".jsonl"))
                if trace.base is not None:  # the trace's relative paths are the ones named here
                    trace = replace(trace, base=os.getcwd())
            return CheckResult(prop, Verdict(record["verdict"]), f"{CACHED}: {record['engine']}", trace,
                               record.get("bound"), record.get("reason", ""), 0.0, record.get("states"))
        except (OSError, ValueError, KeyError, TypeError, CarveError):
            return None

    def store(self, entry: CacheKey, results: Iterable[CheckResult]) -> None:
        """Keep the definite ones of ``results`` (a cache that cannot be written is skipped)."""
        kept = [r for r in results if r.verdict in _KEPT and not r.engine.startswith(CACHED)]
        if not kept:
            return
        folder = self._folder(entry)
        try:
            folder.mkdir(parents=True, exist_ok=True)
            for result in kept:
                self._store_one(folder / self._stem(result.property), result)
        except OSError as error:
            print(f"note: the cache {self.directory} cannot be written ({error.strerror}): results are not kept",
                  file=sys.stderr)

    def load_lints(self, entry: CacheKey) -> list[Lint] | None:
        """The tree's lints under ``entry``, or None when they were not kept."""
        try:
            records = json.loads((self._folder(entry) / _LINTS).read_text(encoding="utf-8"))
            return [Lint(r["rule"], r["message"], SourceLocation(r["file"], r["line"], r["column"])) for r in records]
        except (OSError, ValueError, KeyError, TypeError):
            return None

    def store_lints(self, entry: CacheKey, lints: Iterable[Lint]) -> None:
        records = [{"rule": item.rule, "message": item.message, "file": item.location.file,
                    "line": item.location.line, "column": item.location.column} for item in lints]
        folder = self._folder(entry)
        try:
            folder.mkdir(parents=True, exist_ok=True)
            _atomic(folder / _LINTS, lambda path: path.write_text(json.dumps(records), encoding="utf-8"))
        except OSError:
            pass  # the lints are found again next time

    @staticmethod
    def _store_one(stem: Path, result: CheckResult) -> None:
        if result.trace is not None:
            _atomic(stem.with_suffix(".jsonl"), lambda path: write_jsonl(result.trace, path))  # type: ignore[arg-type]
        record = {"property": result.property.name, "verdict": result.verdict.value, "engine": result.engine,
                  "bound": result.bound, "reason": result.reason, "seconds": result.seconds,
                  "states": result.states, "trace": result.trace is not None}
        _atomic(stem.with_suffix(".json"), lambda path: path.write_text(json.dumps(record), encoding="utf-8"))


def _atomic(target: Path, write: Callable[[Path], object]) -> None:
    handle, name = tempfile.mkstemp(dir=target.parent, prefix=".", suffix=target.suffix)
    os.close(handle)
    temporary = Path(name)
    try:
        write(temporary)
        temporary.replace(target)
    finally:
        temporary.unlink(missing_ok=True)

