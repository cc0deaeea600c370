"""The type stubs `reppo/_reppo.pyi` against the native module (issue 41 item 3): the same
public names, and for every function, method and constructor the same parameters in the
same order with the same defaults, read from the module itself (`__text_signature__`,
which PyO3 writes from each `#[pyo3(signature = ...)]`) and from the stubs with `ast`."""

import ast
import inspect
from pathlib import Path

import reppo._reppo as native

STUBS = Path(native.__file__).with_name("_reppo.pyi")
NO_DEFAULT = "<required>"


def _stub_params(fn: ast.FunctionDef, method: bool) -> list[tuple[str, object]]:
    args = fn.args
    if args.vararg or args.kwarg:
        raise AssertionError(f"{fn.name}: *args/**kwargs in a stub")
    positional = args.posonlyargs + args.args
    defaults = [NO_DEFAULT] * (len(positional) - len(args.defaults)) + [ast.literal_eval(d) for d in args.defaults]
    out = list(zip([a.arg for a in positional], defaults))
    out += [(a.arg, NO_DEFAULT if d is None else ast.literal_eval(d)) for a, d in zip(args.kwonlyargs, args.kw_defaults)]
    is_static = any(isinstance(d, ast.Name) and d.id == "staticmethod" for d in fn.decorator_list)
    if method and not is_static:
        assert out and out[0][0] == "self", f"{fn.name}: a method's first parameter is self"
        out = out[1:]
    return out


def _native_params(obj) -> list[tuple[str, object]]:
    sig = inspect.signature(obj)
    return [
        (name, NO_DEFAULT if p.default is inspect.Parameter.empty else p.default)
        for name, p in sig.parameters.items()
        if name != "self"
    ]


def _stub_module():
    tree = ast.parse(STUBS.read_text())
    functions, classes, constants = {}, {}, set()
    for node in tree.body:
        if isinstance(node, ast.FunctionDef):
            functions[node.name] = node
        elif isinstance(node, ast.ClassDef):
            classes[node.name] = node
        elif isinstance(node, ast.AnnAssign):
            constants.add(node.target.id)
    return functions, classes, constants


def _public(names):
    return {n for n in names if not n.startswith("_")}


def test_the_type_stubs_match_the_native_module():
    functions, classes, constants = _stub_module()
    names = _public(n for n in dir(native) if not n.startswith("__"))
    stubbed = _public(functions) | _public(classes) | _public(constants)
    assert sorted(names - stubbed) == [], "in the module, not in the stubs"
    assert sorted(stubbed - names) == [], "in the stubs, not in the module"
    for name in _public(functions):
        assert _stub_params(functions[name], False) == _native_params(getattr(native, name)), name
    for name, cls in ((n, classes[n]) for n in _public(classes)):
        real = getattr(native, name)
        members = {}
        for node in cls.body:
            if isinstance(node, ast.FunctionDef):
                members[node.name] = node
            elif isinstance(node, ast.AnnAssign):
                members[node.target.id] = None
        attrs = _public(k for k in vars(real) if not k.startswith("__"))
        assert sorted(attrs - _public(members)) == [], f"{name}: in the class, not in the stubs"
        assert sorted(_public(members) - attrs) == [], f"{name}: in the stubs, not in the class"
        if "__init__" in members:
            assert real.__text_signature__ is not None, f"{name} has no constructor"
            assert _stub_params(members["__init__"], True) == _native_params(real), f"{name}.__init__"
        else:
            assert real.__text_signature__ is None, f"{name}'s constructor is not in the stubs"
        for m, node in members.items():
            if m.startswith("_") or node is None:
                continue
            attr = inspect.getattr_static(real, m)
            is_property = any(isinstance(d, ast.Name) and d.id == "property" for d in node.decorator_list)
            if is_property:
                assert type(attr).__name__ == "getset_descriptor", f"{name}.{m} is not a property"
                continue
            assert callable(getattr(real, m)), f"{name}.{m} is not a method"
            assert _stub_params(node, True) == _native_params(getattr(real, m)), f"{name}.{m}"
