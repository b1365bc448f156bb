"""carve: verify BehaviorTree.CPP trees against skill contracts, and run them.

The Python API (``docs/api.md``): ``carve.load_tree``, ``carve.verify``, ``carve.tick``,
``carve.run``, ``carve.read_trace`` and the records they return. They are imported on
first use (PEP 562), so ``import carve`` (and the command line) loads nothing more.
"""

#: The release; pyproject.toml reads it, so the installed metadata says the same.
__version__ = "0.1.0"
#: The name carve is installed under: PyPI's "carve" is an unrelated project.
DISTRIBUTION = "carve-bt"

#: The API's names and the modules that define them.
_API = {
    "load_tree": "carve.api", "verify": "carve.api", "tick": "carve.api", "run": "carve.api",
    "read_trace": "carve.api", "leaf_script": "carve.api", "Verification": "carve.api",
    "CarveError": "carve.errors", "SourceLocation": "carve.errors",
    "Tree": "carve.model.ir",
    "CheckResult": "carve.check.verdict", "Verdict": "carve.check.verdict",
    "Trace": "carve.runtime.trace", "TraceStep": "carve.runtime.trace", "TraceEvent": "carve.runtime.trace",
    "LeafScript": "carve.runtime.scripted",
    "RunOptions": "carve.runtime.run", "RunResult": "carve.runtime.run",
}
__all__ = ["DISTRIBUTION", "__version__", *_API]

# typing.TYPE_CHECKING without importing typing (a few ms the command line would pay);
# mypy reads any name TYPE_CHECKING as true
TYPE_CHECKING = False

if TYPE_CHECKING:  # "import X as X": what a type checker sees carve export
    from carve.api import Verification as Verification
    from carve.api import leaf_script as leaf_script
    from carve.api import load_tree as load_tree
    from carve.api import read_trace as read_trace
    from carve.api import run as run
    from carve.api import tick as tick
    from carve.api import verify as verify
    from carve.check.verdict import CheckResult as CheckResult
    from carve.check.verdict import Verdict as Verdict
    from carve.errors import CarveError as CarveError
    from carve.errors import SourceLocation as SourceLocation
    from carve.model.ir import Tree as Tree
    from carve.runtime.run import RunOptions as RunOptions
    from carve.runtime.run import RunResult as RunResult
    from carve.runtime.scripted import LeafScript as LeafScript
    from carve.runtime.trace import Trace as Trace
    from carve.runtime.trace import TraceEvent as TraceEvent
    from carve.runtime.trace import TraceStep as TraceStep

def __getattr__(name: str) -> object:
    module = _API.get(name)
    if module is None:
        raise AttributeError(f"module 'carve' has no attribute '{name}'")
    from importlib import import_module

    value = getattr(import_module(module), name)
    globals()[name] = value  # the next lookup is a plain attribute
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_API})
