"""The module's surface (docs/python.md): every bound member has a docstring, signatures
show types and defaults (no object addresses), bad arguments raise ValueError (wrong
shape) or TypeError (wrong type) with a short message naming the argument."""
import inspect
import re

import numpy as np
import pytest

import juggler as j


def members():
    m = j._juggler
    for name in dir(m):
        if name.startswith("_"):
            continue
        o = getattr(m, name)
        if inspect.isclass(o):
            enum = hasattr(o, "__members__")
            for k, v in o.__dict__.items():
                if k.startswith("__") and k != "__init__":
                    continue
                if enum and (k in o.__members__ or k in ("name", "value", "__init__")):
                    continue  # pybind11's own enum machinery
                yield f"{name}.{k}", k, v
        elif callable(o):
            yield name, name, o


def own_text(doc, name):
    """The docstring without pybind11's signature lines."""
    lines = [l for l in (doc or "").splitlines() if l.strip()]
    return [l for l in lines if not re.match(r"^\s*(\d+\. )?" + re.escape(name) + r"\(", l)
            and not l.startswith("Overloaded")]


def test_every_bound_member_has_a_docstring():
    missing = []
    for full, name, v in members():
        ok = bool((v.__doc__ or "").strip()) if isinstance(v, property) else bool(own_text(v.__doc__, name))
        if not ok:
            missing.append(full)
    assert missing == [], missing


def test_signatures_show_types_and_defaults():
    bad = []
    for full, name, v in members():
        doc = v.__doc__ or ""
        if " at 0x" in doc:
            bad.append(f"{full}: an object address as a default")
        # the first signature (the typed overload) names every argument's type
        first = next((l for l in doc.splitlines() if re.match(r"^\s*(1\. )?" + re.escape(name) + r"\(", l)), "")
        if re.search(r": object\b", first):
            bad.append(f"{full}: an argument typed object: {first[:120]}")
    assert bad == [], bad
    assert "x0: array_like (n,)" in j.least_squares.__doc__
    assert "options: juggler._juggler.ImpactOptions = ImpactOptions()" in j.make_default_impact_solver.__doc__


@pytest.mark.parametrize("call, kind, text", [
    (lambda: j.BallState([0, 0, 0], [1, 2]), ValueError, "BallState velocity: expected 3 numbers (m/s), got shape (2,)"),
    (lambda: j.BallState("abc", [1, 2, 3]), TypeError, "BallState position: expected 3 numbers (m), got str"),
    (lambda: j.BallState([0, 0, 0], [1, 2, 3], np.zeros((3, 3))), ValueError, "BallState spin: expected 3 numbers"),
    (lambda: j.make_default_impact_solver().solve(j.BallState([0.25, 0, 0.4], [1.65, -0.2, 0.05]), 0.3, 0.5,
                                                  np.zeros(2)),
     ValueError, "ImpactSolver.solve target: expected 3 numbers (m), got shape (2,)"),
    (lambda: j.make_default_impact_solver().solve("x", 0.3, 0.5, np.zeros(3)), TypeError,
     "ImpactSolver.solve measured: expected a BallState, got str"),
    (lambda: j.least_squares(lambda x: x, [[1, 2], [3, 4]]), ValueError, "least_squares x0: expected a 1-D array"),
])
def test_bad_arguments_raise_short_errors(call, kind, text):
    with pytest.raises(kind) as e:
        call()
    assert str(e.value).startswith(text) and len(str(e.value)) < 120, str(e.value)


def test_the_fallback_overloads_leave_good_calls_alone():
    x = j.BallState([0.25, 0, 0.4], [1.65, -0.2, 0.05])
    assert np.array_equal(x.v, [1.65, -0.2, 0.05]) and np.array_equal(x.w, np.zeros(3))
    plan = j.make_default_impact_solver().solve(x, 0.3, 0.5, [0.0, 0.0, 0.0])  # a list target is fine
    assert plan.status == j.ImpactStatus.ok
    assert np.max(np.abs(plan.v_plus - [-1.550312, 0.123286, 2.549615])) < 1e-6  # case 1's first throw
