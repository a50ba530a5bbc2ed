"""The type stub (constrained_servo.pyi) names exactly what the module has, class by class."""

import ast
import inspect
from pathlib import Path

import constrained_servo as cs

STUB = Path(__file__).resolve().parents[1] / "constrained_servo.pyi"


def stub_names():
    tree = ast.parse(STUB.read_text())
    functions, classes = set(), {}
    for node in tree.body:
        if isinstance(node, ast.FunctionDef):
            functions.add(node.name)
        elif isinstance(node, ast.ClassDef):
            members = {n.name for n in node.body if isinstance(n, ast.FunctionDef)}
            members |= {n.target.id for n in node.body if isinstance(n, ast.AnnAssign)}
            classes[node.name] = {m for m in members if not m.startswith("__") or m == "__init__"}
    return functions, classes


def public(names):
    return {n for n in names if not n.startswith("_")}


def test_the_stub_has_every_function_and_class_and_no_other():
    functions, classes = stub_names()
    module_functions = public(n for n, v in vars(cs).items() if inspect.isbuiltin(v))
    module_classes = public(n for n, v in vars(cs).items() if isinstance(v, type))
    assert functions == module_functions
    assert set(classes) == module_classes


def test_every_class_member_is_in_the_stub():
    _, classes = stub_names()
    for name, members in classes.items():
        cls = getattr(cs, name)
        has_init = cls.__new__ is not object.__new__ or "__init__" in members
        assert public(members) == public(vars(cls)), name
        assert has_init or "__init__" not in members, name


def test_docstrings_name_the_equations():
    for name, number in [("generic_weight", "12"), ("injection", "44"), ("minimal_weight", "42"), ("progress", "49"), ("adaptive_gain", "50"), ("control_law", "17")]:
        assert f"eq {number}" in getattr(cs, name).__doc__, name
    assert "eq 17" in cs.Controller.__doc__ and "eq 11" in cs.Limits.__doc__
