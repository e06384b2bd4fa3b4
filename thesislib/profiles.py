"""Run profiles, the chapter objects' generic machinery, and parameter validation.

Every notebook runs at one of three profiles (see CONTRIBUTING): ``smoke`` exercises every
code path in seconds, ``book`` is what the built book shows, ``full`` is the thesis's scale.

Each notebook is described by one :class:`Chapter`, declared next to the code it drives
(``thesislib/<topic>/chapters.py``) and found by :func:`chapters`: its parameters, each a
:class:`Param` with its type, bounds, meaning and the value of every profile; the constraints
between them; the notebook-level :class:`~thesislib.options.Option` s; the schema of its metrics (:class:`Field`);
its claims (:class:`thesislib.claims.Claim`), each measured by that notebook; the thesis's chapter
it belongs to (``thesis_chapter``); and the thesis's reference figures. Params and claims are
declared by keyword, a Param's help in one line: a parameter's reasons and history go in its
chapter module's docstring.

:meth:`Chapter.resolve` (or :func:`resolve_notebook`) turns a notebook's parameters cell into
validated, resolved parameters and raises :class:`ValueError` naming the parameter and what is
allowed *before* any work starts.

**Seed blocks.** A notebook's ``seed`` left at ``None`` is its profile's block,
:data:`SEED_BLOCKS`: ``smoke`` and ``book`` start at 0 (so that their results are those they were),
``full`` at 1 000 000, so that a ``full`` run reuses no seed of ``book`` or ``smoke``. From a base
of 0, every additive rule of the notebooks (run ``k``: ``seed + k``; 05's runs ``seed + 1000 r`` and
caps ``10 000 + seed``, ``20 000 + seed``; 06's extra runs ``seed + 100 + r``; 07's pilots
``seed + 1000 + i``) stays far below 1 000 000, and every data set's seed (``3 * seed + j``,
``4 * seed + j``, ``seed + 1``) below 4, so its scenes and frames (``data seed * 1 000 000 + k``)
and sequences (``data seed * 1000 + k``) stay below the first of ``full``'s (10**12 and 3 * 10**9).
A seed is below :data:`SEED_LIMIT`: it reaches numpy's legacy ``np.random.seed``, which takes only
seeds below 2**32; what is derived from it stays below 2**63 (numpy's int64, torch's generators)
and a sequence set's seed at most 2**40 (:func:`thesislib.traffic.sim.sequences.generate_sequences`).
``tests/test_seed_blocks.py`` enumerates every rule's seeds at each profile and checks both.
"""

from __future__ import annotations

import difflib
import functools
import importlib
import inspect
import json
import os
import pkgutil
import types
from dataclasses import KW_ONLY, dataclass, field, replace
from typing import Any, Callable, Mapping

from .arguments import counts_ok, integer, names_ok, number, parse_counts  # noqa: F401 (the chapters' checks)
from .machine import WORKERS_HELP, FromMachine, Threads, Workers
from .options import EXECUTOR_OPTIONS, EXECUTORS, Option, check_executor, non_empty_path  # noqa: F401

PROFILES = ("smoke", "book", "full")
# each profile's base seed, the seed of a notebook whose seed is left at None (see the module's doc)
SEED_BLOCKS = {"smoke": 0, "book": 0, "full": 1_000_000}
SEED_LIMIT = 2 ** 32  # a notebook's seed reaches np.random.seed, which takes only seeds below 2**32
DEVICES = ("auto", "cpu", "cuda")
PROFILE_ENV = "THESISLIB_PROFILE"
KINDS = (int, float, str)  # the types a Param may have
HELP_WIDTH = 90  # a Param's help: one line of at most this many characters


@dataclass(frozen=True)
class Param:
    """One profile-dependent parameter: its type, then by keyword each profile's value, its meaning
    and its bounds: ``Param(int, smoke=16, book=240, full=5000, help="scenes per family", low=8)``.

    ``kind`` is the Python type ``int``, ``float`` or ``str``; ``low``/``high`` bound numbers
    (inclusive); ``choices`` restricts strings; ``optional`` lets a profile's value be ``None`` (its
    meaning in ``help``), which an explicit value overrides. ``help`` is one short line (at most
    :data:`HELP_WIDTH` characters): it is what ``papermill --help-notebook`` and the parameters
    cell's comment show; a parameter's reasons and history go in its chapter module's docstring.

    A profile's value may be a :class:`~thesislib.machine.FromMachine` rule, decided by this
    machine when the parameters resolve (:meth:`workers`, :meth:`threads`): an explicit value
    still wins, and is checked as any other.
    """

    kind: type
    _: KW_ONLY
    smoke: Any
    book: Any
    full: Any
    help: str
    low: float | None = None
    high: float | None = None
    choices: tuple[str, ...] | None = None
    optional: bool = False

    def __post_init__(self):
        if not isinstance(self.kind, type) or self.kind not in KINDS:
            raise TypeError(f"kind must be one of {', '.join(k.__name__ for k in KINDS)} (the Python type, not its "
                            f"name); got {self.kind!r}")
        one_line = isinstance(self.help, str) and self.help.strip() and "\n" not in self.help
        if not one_line or len(self.help) > HELP_WIDTH:
            raise ValueError(f"help must be one line of 1 to {HELP_WIDTH} characters (a parameter's reasons go in its "
                             f"chapter module's docstring); got {len(str(self.help))} characters: {self.help!r}")
        if "=" in self.help:  # papermill --help-notebook skips a parameters-cell line with two '=' signs
            raise ValueError(f"help may not contain '=' (papermill could not read the parameter); got {self.help!r}")
        if self.kind is not int and any(isinstance(getattr(self, p), FromMachine) for p in PROFILES):
            raise TypeError("only an int parameter may take its value from the machine")

    @classmethod
    def workers(cls, *, smoke_mib: float, book_mib: float, full_mib: float, help: str = WORKERS_HELP) -> "Param":
        """A chapter's ``workers``: the cores, capped so that as many workers of ``<profile>_mib`` MiB
        (one worker's measured peak) fit in the memory available (:class:`~thesislib.machine.Workers`)."""
        return cls(int, smoke=Workers(smoke_mib), book=Workers(book_mib), full=Workers(full_mib), low=1, high=64,
                   help=help)

    @classmethod
    def threads(cls, *, jobs: Callable[[Mapping[str, Any]], int], smoke: int, book: int, full: int, help: str):
        """Torch threads of each of ``jobs(resolved)`` jobs side by side: the cores, at most ``workers``
        shared out among them, at most the profile's count (:class:`~thesislib.machine.Threads`)."""
        return cls(int, smoke=Threads(jobs, smoke), book=Threads(jobs, book), full=Threads(jobs, full), low=1,
                   high=64, help=help)

    def from_machine(self, profile: str) -> bool:
        """Whether this machine decides the value of ``profile``."""
        return isinstance(getattr(self, check_profile(profile)), FromMachine)

    def default(self, profile: str, resolved: Mapping[str, Any] | None = None) -> Any:
        """The value of ``profile``; one that this machine decides, from the parameters
        ``resolved`` so far (``workers`` for :meth:`threads`), kept within ``low`` and ``high``."""
        value = getattr(self, check_profile(profile))
        if not isinstance(value, FromMachine):
            return value
        value = value.value(resolved or {})
        value = value if self.high is None else min(value, int(self.high))
        return value if self.low is None else max(value, int(self.low))

    def shown(self, profile: str) -> str:
        """The value of ``profile`` as the tables show it (a machine's rule by its name)."""
        return str(getattr(self, check_profile(profile)))

    def check(self, name: str, value: Any) -> Any:
        """``value`` converted to the parameter's type, or a ``ValueError`` naming ``name``."""
        if self.kind is int:
            return integer(name, value, self.low, self.high, optional=self.optional)
        if self.kind is float:
            return number(name, value, self.low, self.high, optional=self.optional)
        if value is None and self.optional:
            return None
        if not isinstance(value, str):
            raise ValueError(f"{name} must be a string, got {value!r}")
        if self.choices is not None and value not in self.choices:
            raise ValueError(f"{name} must be one of {', '.join(self.choices)}; got {value!r}")
        return value


@dataclass(frozen=True)
class Field:
    """One top-level entry of a notebook's ``metrics``: its JSON type, its meaning, and optionally
    ``parse``, which turns the JSON value into the typed value that claims read (JSON keys are
    strings: ``parse`` gives back the integers)."""

    type: type | tuple[type, ...]
    help: str
    parse: Callable[[Any], Any] | None = None


SUMMARY = Field(list, "the lines of the notebook's closing summary, computed from its run")

class MetricsView:
    """A results file's metrics as fields of its chapter's schema: ``view.param_counts``.

    Reading a field the schema does not declare is a programming error (``AttributeError``);
    a declared field that the file lacks (made by older code) raises ``KeyError``.
    """

    def __init__(self, chapter: "Chapter", metrics: Mapping[str, Any]):
        self._chapter, self._metrics = chapter, metrics

    def __getattr__(self, name: str) -> Any:
        if name.startswith("_"):
            raise AttributeError(name)
        spec = self._chapter.metrics.get(name)
        if spec is None:
            raise AttributeError(f"{name!r} is not a metric of {self._chapter.notebook}; its schema has "
                                 f"{', '.join(self._chapter.metrics)}")
        value = self._metrics[name]
        return spec.parse(value) if spec.parse is not None else value

    def get(self, name: str, default: Any = None) -> Any:
        try:
            return getattr(self, name)
        except KeyError:
            return default


@dataclass(frozen=True)
class Constraint:
    """A rule between parameters: ``test(resolved)`` must hold; ``message`` says what is allowed and
    ``names`` are the parameters it involves, whose values the error shows."""

    test: Callable[[dict], bool]
    message: str
    names: tuple[str, ...]


# The thesis's chapters that notebooks reproduce: a Chapter's thesis_chapter (the book's page and the
# forest plot group its claims by it, as "Chapter 3")
THESIS_CHAPTERS = (3, 4)


@dataclass(frozen=True, kw_only=True)  # every field by name: a new field cannot shift the others
class Chapter:
    """Everything one notebook declares: see the module's docstring.

    ``thesis_chapter`` is the number of the thesis's chapter (one of :data:`THESIS_CHAPTERS`) that
    the notebook belongs to; :attr:`thesis_chapter_name` is how the book names it ("Chapter 3").
    Its claims take their ``notebook`` from it: a claim names one only where it is measured by a
    variant of this notebook (``03_relationship_models-vmrd``), and any other is refused.
    """

    notebook: str  # the notebook's file name without .ipynb
    title: str
    params: Mapping[str, Param]
    metrics: Mapping[str, Field]
    thesis_chapter: int | None = None  # required: one of THESIS_CHAPTERS (None is refused)
    constraints: tuple[Constraint, ...] = ()
    options: Mapping[str, Option] = field(default_factory=dict)
    claims: tuple = ()  # of thesislib.claims.Claim; each claim's notebook is bound to this one
    references: Mapping[str, Any] = field(default_factory=dict)  # the thesis's figures, quoted once
    seed_help: str = "base random seed; run k uses seed + k"
    device_help: str = "auto | cpu | cuda"
    cpu_only: bool = False  # computes on the CPU whatever device says (and records cpu)
    jobs: bool = False  # its independent runs go through thesislib.jobs (any executor); else local only
    # prepare(params) adjusts the resolved parameters in place before the run opens (a data source
    # checked, the families it implies) and returns the keywords of thesislib.results.Run
    prepare: Callable[[dict], dict] | None = None

    @property
    def thesis_chapter_name(self) -> str:
        """The thesis's chapter as the book names it: ``"Chapter 3"``."""
        return f"Chapter {self.thesis_chapter}"

    @property
    def all_options(self) -> dict[str, Option]:
        """The chapter's own options, then the executor options every notebook accepts."""
        return {**self.options, **EXECUTOR_OPTIONS}

    def claim(self, key: str):
        """The claim named ``key`` (its δ and Δ: ``chapter.claim(key).effects``)."""
        for c in self.claims:
            if c.key == key:
                return c
        raise ValueError(f"claim must be one of {', '.join(c.key for c in self.claims)}; got {key!r}")

    def defaults(self, profile: str, given: Mapping[str, Any] | None = None) -> dict[str, Any]:
        """Every parameter's value at ``profile``, those that this machine decides among them; with
        ``given`` (a run's resolved parameters), a value that follows from others (``detector_threads``
        from ``workers``) is the one that follows from the run's own."""
        check_profile(profile)
        return _defaults(profile, self.params, given or {})

    def __post_init__(self):
        if type(self.thesis_chapter) is not int or self.thesis_chapter not in THESIS_CHAPTERS:
            raise ValueError(f"{self.notebook}: thesis_chapter must be the number of the thesis's chapter it belongs "
                             f"to, one of {', '.join(map(str, THESIS_CHAPTERS))}; got {self.thesis_chapter!r}")
        for c in self.constraints:
            unknown = [n for n in c.names if n not in self.params and n not in STANDARD_NAMES]
            if not c.names or unknown:
                raise ValueError(f"{self.notebook}: a constraint names parameters it has not: {unknown or 'none'}")
        object.__setattr__(self, "claims", tuple(self._bound(c) for c in self.claims))

    def _bound(self, claim):
        """``claim`` with this chapter's notebook, unless it names this notebook or a variant of it
        (``<notebook>-<variant>``, a run on other data); a claim naming another is refused."""
        named = claim.notebook
        if not named:
            return replace(claim, notebook=self.notebook)
        variant = named.startswith(self.notebook + "-") and len(named) > len(self.notebook) + 1
        if named != self.notebook and not variant:
            raise ValueError(f"{self.notebook}: claim {claim.key} names notebook {named!r}; a chapter's claims are "
                             f"measured by its notebook (leave notebook out) or a variant of it "
                             f"({self.notebook}-<variant>)")
        return claim

    def resolve(self, profile: str, **params: Any) -> dict[str, Any]:
        """:func:`resolve` against this chapter's parameters, then its constraints."""
        resolved = resolve(profile, self.params, **params)
        for c in self.constraints:
            if not c.test(resolved):
                raise ValueError(f"{c.message}; got " + ", ".join(f"{k}={resolved[k]}" for k in c.names))
        return resolved

    def resolve_scope(self, scope: Mapping[str, Any]) -> dict[str, Any]:
        """The parameters of a notebook's parameters cell, read from its ``scope`` (``globals()``
        after papermill injected its values), resolved and checked, with the options; a name there
        that is no parameter of this notebook (``-p seeed 3``) is refused naming the closest one,
        before any work, where papermill would only warn and run with the defaults."""
        known = [*STANDARD_NAMES, *self.all_options, *self.params]
        unknown = sorted(n for n, v in scope.items() if _user_name(n, v) and n not in known)
        if unknown:
            close = difflib.get_close_matches(unknown[0], known, n=1)
            hint = f"; did you mean {close[0]}?" if close else ""
            raise ValueError(f"{unknown[0]} is not a parameter of {self.notebook}{hint} Its parameters: "
                             f"{', '.join(known)}")
        missing = [n for n in STANDARD_NAMES if n not in scope]
        if missing:
            raise ValueError(f"the scope lacks {', '.join(missing)}: pass the notebook's globals() after its "
                             "parameters cell")
        resolved = self.resolve(scope["profile"], seed=scope["seed"], device=scope["device"],
                                results_dir=scope["results_dir"], **{n: scope.get(n) for n in self.params})
        for name, option in self.all_options.items():
            resolved[name] = option.validate(name, scope.get(name, option.default))
        if not self.jobs and resolved["executor"] != "local":
            raise ValueError(f"executor: the runs of {self.notebook} do not go through thesislib.jobs yet, so only "
                             f"'local' runs them; got {resolved['executor']!r}")
        return resolved

    def resolve_lines(self) -> str:
        """The opening lines of the notebook's second code cell, as :mod:`tools.parameters_cell`
        writes them: the parameters resolved from the cell above."""
        return ("from thesislib.notebook import start\n\n"
                f'nb = start("{self.notebook}", globals())  # parameters checked before any work; seeds set\n'
                "params, used_device = nb.params, nb.device\n")

    def view(self, metrics: Mapping[str, Any]) -> MetricsView:
        return MetricsView(self, metrics)

    def check_metrics(self, metrics: Mapping[str, Any]) -> list[str]:
        """What is wrong with ``metrics`` against the schema (missing, undeclared or mistyped
        fields, a ``parse`` that fails); empty when nothing is."""
        problems = [f"missing field {name!r}" for name in self.metrics if name not in metrics]
        problems += [f"undeclared field {name!r}" for name in metrics
                     if name not in self.metrics and name != "primary"]  # results.mark_primary's derived ones
        for name, spec in self.metrics.items():
            if name not in metrics:
                continue
            value = metrics[name]
            if not isinstance(value, spec.type):
                problems.append(f"{name!r} is a {type(value).__name__}, the schema says {spec.type}")
            elif spec.parse is not None:
                try:
                    spec.parse(value)
                except (KeyError, TypeError, ValueError) as error:
                    problems.append(f"{name!r} does not parse: {error!r}")
        return problems

    def parameters_cell(self) -> str:
        """The source of the notebook's parameters cell, as :mod:`tools.parameters_cell` writes it
        (``papermill --help-notebook`` reads each comment as the parameter's meaning)."""
        lines = ["import os", "from typing import Optional", "",
                 'profile: str = os.environ.get("THESISLIB_PROFILE", "book")  # smoke | book | full',
                 f"seed: Optional[int] = None  # {self.seed_help}; None: the profile's block",
                 'results_dir: str = "results"  # where the results file is written (relative: from the repository root)',
                 f'device: str = "auto"  # {self.device_help}']
        lines += [f"{name}: {o.annotation} = {_literal(o.default)}  # {o.help}"
                  for name, o in self.all_options.items()]
        for name, p in self.params.items():
            suffix = "" if p.optional else "; None: the profile's default"
            suffix = "; None: from this machine" if any(p.from_machine(q) for q in PROFILES) else suffix
            lines.append(f"{name}: Optional[{p.kind.__name__}] = None  # {p.help}{suffix}")
        return "\n".join(lines)


STANDARD_NAMES = ("profile", "seed", "results_dir", "device")
_NOTEBOOK_NAMES = frozenset({"In", "Out", "get_ipython", "exit", "quit", "open"})  # IPython's own


def _user_name(name: str, value: Any) -> bool:
    """Whether ``name`` in a notebook's scope is a value a user (or papermill) set, not an import,
    IPython's own name or a private one."""
    if name.startswith("_") or name in _NOTEBOOK_NAMES:
        return False
    if isinstance(value, types.ModuleType) or inspect.isclass(value) or inspect.isroutine(value):
        return False
    return getattr(value, "__module__", None) != "typing"


def resolve_scope(notebook: str, scope: Mapping[str, Any]) -> dict[str, Any]:
    """:meth:`Chapter.resolve_scope` of the chapter of ``notebook``."""
    return chapter(notebook).resolve_scope(scope)


def _literal(value: Any) -> str:
    """``value`` as the parameters cell writes it (strings in double quotes, as the others)."""
    return json.dumps(value) if isinstance(value, str) else repr(value)


@functools.cache
def chapters() -> dict[str, Chapter]:
    """Every notebook's chapter, by notebook name in book order: the :class:`Chapter` objects of
    the modules ``thesislib.<topic>.chapters``."""
    import thesislib

    found: dict[str, Chapter] = {}
    for info in pkgutil.iter_modules(thesislib.__path__):
        if not info.ispkg:
            continue
        try:
            module = importlib.import_module(f"thesislib.{info.name}.chapters")
        except ModuleNotFoundError as error:
            if error.name != f"thesislib.{info.name}.chapters":
                raise
            continue
        for value in vars(module).values():
            if isinstance(value, Chapter):
                if value.notebook in found:
                    raise RuntimeError(f"two chapters declare {value.notebook}")
                found[value.notebook] = value
    return dict(sorted(found.items()))


def chapter(notebook: str) -> Chapter:
    """The chapter of ``notebook`` (its file name without ``.ipynb``; a variant's suffix such as
    ``-vmrd`` is dropped)."""
    known = chapters()
    base = notebook.split("-")[0]
    if base not in known:
        raise ValueError(f"notebook must be one of {', '.join(known)}; got {notebook!r}")
    return known[base]


def default_profile() -> str:
    """The profile named by ``THESISLIB_PROFILE``, else ``book``."""
    return os.environ.get(PROFILE_ENV, "book")


def check_profile(profile: Any) -> str:
    if profile not in PROFILES:
        raise ValueError(f"profile must be one of {', '.join(PROFILES)}; got {profile!r}")
    return profile


def seed_block(profile: str) -> int:
    """The base seed of ``profile`` (:data:`SEED_BLOCKS`): a notebook's seed when it is left at ``None``."""
    return SEED_BLOCKS[check_profile(profile)]


def check_seed(seed: Any) -> int:
    """``seed`` as an ``int`` in ``[0, SEED_LIMIT)``, or a ``ValueError`` saying what is allowed."""
    seed = integer("seed", seed, low=0)
    if seed >= SEED_LIMIT:
        raise ValueError(f"seed must be below 2**32 (numpy's legacy np.random.seed takes no larger), got {seed}")
    return seed


def check_device(device: Any) -> str:
    if device not in DEVICES:
        raise ValueError(f"device must be one of {', '.join(DEVICES)}; got {device!r}")
    return device


def resolve(
    profile: str,
    params: Mapping[str, Param],
    *,
    seed: int | None = None,
    device: str = "auto",
    results_dir: str = "results",
    **overrides: Any,
) -> dict[str, Any]:
    """Resolve a notebook's parameters against their profile values and validate them.

    An override of ``None`` means "the profile's value", and a ``seed`` of ``None`` the profile's
    block (:data:`SEED_BLOCKS`). Returns a plain dict of every parameter (``profile``, ``seed``,
    ``device``, ``results_dir`` and the profile-dependent ones).
    """
    check_profile(profile)
    seed = seed_block(profile) if seed is None else check_seed(seed)
    check_device(device)
    if not isinstance(results_dir, (str, os.PathLike)) or not str(results_dir):
        raise ValueError(f"results_dir must be a non-empty path, got {results_dir!r}")
    unknown = set(overrides) - set(params)
    if unknown:
        raise ValueError(
            f"unknown parameter(s) {', '.join(sorted(unknown))}; allowed: {', '.join(sorted(params))}"
        )
    resolved: dict[str, Any] = {"profile": profile, "seed": seed, "device": device, "results_dir": str(results_dir)}
    given = {name: param.check(name, value) for name, param in params.items()
             if (value := overrides.get(name)) is not None}  # an explicit value wins, checked as any other
    values = _defaults(profile, params, given)
    for name, param in params.items():
        resolved[name] = given[name] if name in given else param.check(name, values[name])
    return resolved


def _defaults(profile: str, params: Mapping[str, Param], given: Mapping[str, Any]) -> dict[str, Any]:
    """Each parameter's ``given`` value, else its profile's: the fixed ones first, then those that
    this machine decides, in their rules' stage order (``workers`` before what follows from it),
    each from those before it; in the parameters' order."""
    values = {name: given[name] if name in given else p.default(profile)
              for name, p in params.items() if name in given or not p.from_machine(profile)}
    ruled = [name for name in params if name not in values]
    for name in sorted(ruled, key=lambda n: getattr(params[n], profile).stage):
        values[name] = params[name].default(profile, {**given, **values})
    return {name: values[name] for name in params}


def resolve_notebook(notebook: str, profile: str, **params: Any) -> dict[str, Any]:
    """:meth:`Chapter.resolve` of the chapter of ``notebook``."""
    return chapter(notebook).resolve(profile, **params)


def describe(params: Mapping[str, Param]) -> str:
    """A Markdown table of a notebook's profile values (for the book and the README)."""
    lines = ["| parameter | meaning | " + " | ".join(PROFILES) + " |", "|---|---|" + "---|" * len(PROFILES)]
    for name, p in params.items():
        cells = " | ".join(f"`{p.shown(profile)}`" for profile in PROFILES)
        lines.append(f"| `{name}` | {p.help} | {cells} |")
    return "\n".join(lines)
