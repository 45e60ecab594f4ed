"""The preconditioner table of the fast Newton solver (core.interpolation.preconditioner_choice):
names checked through the table, every entry a NewtonPreconditioner, the pyamg fall-back."""
import inspect

import numpy as np
import pytest

from core.errors import CWFError
from core.interpolation import NewtonOptions, multilevel
from core.interpolation import preconditioner_choice as choice
from core.interpolation.preconditioner_choice import (PRECONDITIONERS, NewtonPreconditioner,
                                                      preconditioner_class)
from core.mesh import TriMesh
from tests.core.fixtures import disc
from tests.core.test_multilevel import _rotating

MEMBERS = ("name", "fallback", "block_vertices", "available", "for_newton", "exact_chains",
           "update", "aslinearoperator")


@pytest.fixture(scope="module")
def problem():
    V, F = disc(rings=3, seed=2)
    track, obj, _ = _rotating(TriMesh(V, F), 5)
    return obj, obj.hessian_structure(), track.linear_z()


def test_the_table_holds_the_choices_default_first():
    assert list(PRECONDITIONERS) == ["spacetime", "amg"]
    assert NewtonOptions().preconditioner == next(iter(PRECONDITIONERS))
    for name, cls in PRECONDITIONERS.items():
        assert cls.name == name
        assert cls.fallback is None or cls.fallback in PRECONDITIONERS
    assert PRECONDITIONERS["spacetime"].fallback is None        # the end of every fall-back


@pytest.mark.parametrize("name", ["multigrid", "", "AMG", None, 3, ("amg",)])
def test_unknown_names_are_refused_naming_the_choices(name):
    msg = f"solver_options.preconditioner: expected one of spacetime, amg, got {name!r}"
    with pytest.raises(CWFError) as err:
        NewtonOptions(preconditioner=name)
    assert str(err.value) == msg
    with pytest.raises(CWFError, match="expected one of spacetime, amg"):
        preconditioner_class(name)
    with pytest.raises(CWFError, match="expected one of spacetime, amg"):
        NewtonOptions.from_mapping({"preconditioner": name})


def test_every_protocol_member_is_named():
    proto = {n for n in vars(NewtonPreconditioner) if not n.startswith("_")}
    proto |= set(inspect.get_annotations(NewtonPreconditioner))
    assert proto == set(MEMBERS)


@pytest.mark.parametrize("name", list(PRECONDITIONERS))
def test_each_entry_satisfies_the_protocol(name, problem):
    obj, hs, Z = problem
    cls = PRECONDITIONERS[name]
    for member in ("available", "for_newton", "exact_chains", "update", "aslinearoperator"):
        assert callable(getattr(cls, member)), member
    if not cls.available():
        pytest.skip(f"{name}: backend not installed")
    prec = cls.for_newton(obj, hs, None, Z, NewtonOptions(preconditioner=name))
    assert isinstance(prec, NewtonPreconditioner)
    assert isinstance(prec.block_vertices, int) and 0 <= prec.block_vertices <= hs.q
    assert isinstance(prec.exact_chains(None), bool)
    assert prec.update(Z) is True                          # projected: always SPD
    M = prec.aslinearoperator()
    assert M.shape == (hs.N, hs.N)
    r = np.random.default_rng(1).standard_normal(hs.N)
    assert float(r @ (M @ r)) > 0


def test_the_amg_entry_falls_back_without_pyamg(monkeypatch):
    monkeypatch.setattr(multilevel, "_PYAMG", [None])
    assert preconditioner_class("amg") is PRECONDITIONERS["spacetime"]
    assert preconditioner_class("spacetime") is PRECONDITIONERS["spacetime"]
    NewtonOptions(preconditioner="amg")                   # still a valid name


def test_a_table_entry_is_what_newton_runs(monkeypatch, problem):
    """newton_pcg builds the class the table names (a stand-in entry is used)."""
    from core.interpolation import newton_pcg
    obj, hs, Z = problem
    built = []

    class Recording(PRECONDITIONERS["spacetime"]):
        @classmethod
        def for_newton(cls, *a):
            built.append(cls.name)
            return super().for_newton(*a)
    monkeypatch.setitem(choice.PRECONDITIONERS, "spacetime", Recording)
    res = newton_pcg(obj, Z, hs, NewtonOptions(max_iter=2))
    assert built == ["spacetime"] and res.preconditioner == "spacetime"
