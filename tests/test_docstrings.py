"""Every public function and class documents every parameter (numpydoc).

In the manner of python-control's docstring test: for every module of the package, every
function and class named in its ``__all__`` (and defined there), and every public method
defined in such a class's body, has a docstring whose numpydoc ``Parameters`` section
names every parameter of its signature (``self``/``cls``, ``*args`` and ``**kwargs``
excepted). A class's parameters are those of its ``__init__``, documented in the class
docstring (for a dataclass, whose parameters are its fields, in ``Parameters`` or
``Attributes``). Entries may be combined (``r, psi : float``). A method that overrides a base
class's method with the same signature may rely on the base's documentation.
"""

import dataclasses
import inspect
import warnings

import pytest
from numpydoc.docscrape import ClassDoc, FunctionDoc
from package_modules import MODULES, import_or_skip

# Objects exempt from the parameter check, (module, label) -> reason. The test fails when
# an entry is no longer needed. (Empty: every public name documents its parameters.)
ALLOWED: dict[tuple[str, str], str] = {}

SKIPPED_KINDS = (inspect.Parameter.VAR_POSITIONAL, inspect.Parameter.VAR_KEYWORD)


def signature_parameters(obj):
    """Names of the parameters to document: ``obj``'s, or its ``__init__``'s for a class."""
    try:
        sig = inspect.signature(obj.__init__ if inspect.isclass(obj) else obj)
    except (TypeError, ValueError):  # pragma: no cover - builtins without a signature
        return []
    return [p.name for p in sig.parameters.values()
            if p.name not in ("self", "cls") and p.kind not in SKIPPED_KINDS]


def documented_parameters(obj):
    """Names in the numpydoc ``Parameters`` section of ``obj``'s docstring."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # numpydoc warns of unknown sections
        doc = ClassDoc(obj, config={"show_class_members": False}) if inspect.isclass(obj) \
            else FunctionDoc(obj)
    names = set()
    # A dataclass's parameters are its fields: its ``Attributes`` section documents them.
    entries = doc["Parameters"] + (doc["Attributes"] if dataclasses.is_dataclass(obj) else [])
    for entry in entries:
        names.update(n.strip().lstrip("*") for n in entry.name.split(","))
    return names


def base_documents(cls, name, fn):
    """Whether the nearest base class of ``cls`` defining method ``name`` defines it with
    ``fn``'s signature, every parameter documented (there, or further up the same way)."""
    for base in cls.__mro__[1:]:
        other = inspect.unwrap(base.__dict__[name]) if name in base.__dict__ else None
        if isinstance(other, (staticmethod, classmethod)):
            other = other.__func__
        if inspect.isfunction(other):
            if inspect.signature(other) != inspect.signature(fn):
                return False
            return not missing_parameters(other) or base_documents(base, name, other)
    return False


def missing_parameters(obj):
    """Parameters of ``obj``'s signature that its docstring does not document."""
    params = signature_parameters(obj)
    if not params:
        return []
    documented = documented_parameters(obj)
    return [p for p in params if p not in documented]


def public_objects(module):
    """(label, object, owning class or None) for every function, class and public method
    that ``module`` defines and exports."""
    for name in module.__all__:
        obj = getattr(module, name)
        target = inspect.unwrap(obj) if callable(obj) else obj
        if not (inspect.isfunction(target) or inspect.isclass(target)):
            continue  # a constant
        if target.__module__ != module.__name__ or target.__name__ != name:
            continue  # a re-export or an alias: checked where it is defined
        yield name, target, None
        if inspect.isclass(target):
            for attr, member in vars(target).items():
                if attr.startswith("_"):
                    continue
                if isinstance(member, (staticmethod, classmethod)):
                    member = member.__func__
                if inspect.isfunction(member):
                    yield f"{name}.{attr}", inspect.unwrap(member), target


def problems(module):
    """Documentation problems of ``module``: label -> description."""
    found = {}
    for label, obj, owner in public_objects(module):
        if not inspect.getdoc(obj):
            found[label] = "no docstring"
            continue
        missing = missing_parameters(obj)
        if missing and owner is not None and base_documents(owner, obj.__name__, obj):
            missing = []
        if missing:
            found[label] = f"undocumented parameters {missing}"
    return found


@pytest.mark.parametrize("name", MODULES)
def test_public_names_exist(name):
    module = import_or_skip(name)
    assert [n for n in module.__all__ if not hasattr(module, n)] == []


@pytest.mark.parametrize("name", MODULES)
def test_parameters_documented(name):
    module = import_or_skip(name)
    found = problems(module)
    remaining = {k: v for k, v in found.items() if (name, k) not in ALLOWED}
    assert remaining == {}, "\n".join(f"{name}.{k}: {v}" for k, v in remaining.items())
    stale = [k for (m, k) in ALLOWED if m == name and k not in found]
    assert stale == [], f"allow-listed but documented now: {stale}"


def test_the_check_can_fail():
    """A parameter left out of the docstring is reported."""
    def documented(a, b):
        """Add.

        Parameters
        ----------
        a, b : float
            The terms, in any one unit.
        """

    def undocumented(a, b):
        """Add.

        Parameters
        ----------
        a : float
            The first term.
        """

    class Base:
        def f(self, x):
            """Do.

            Parameters
            ----------
            x : float
                Input.
            """

    class Child(Base):
        def f(self, x):
            """Do it differently."""

        def g(self, y):
            """Other."""

    assert missing_parameters(documented) == []
    assert missing_parameters(undocumented) == ["b"]
    assert base_documents(Child, "f", Child.f)
    assert not base_documents(Child, "g", Child.g)
