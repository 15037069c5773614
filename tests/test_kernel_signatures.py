"""Kernel signatures stay small ("no kernel with more than about 12
arguments"): every ``@njit`` function of the couplings that is not an
``inline="always"`` helper (numba folds those into their caller) takes at most
MAX_ARGS (14) arguments; state travels grouped in a few arrays or tuples. The
couplings are checked (the fluid-coupling interface); the DEM's contact and
integration kernels still take their state array by array (21-30 arguments)
and are regrouped with the DEM's pair and wall loops."""
import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
MAX_ARGS = 14  # "about 12"


def _kernels(path):
    tree = ast.parse(path.read_text(), filename=str(path))
    for node in ast.walk(tree):
        if not isinstance(node, ast.FunctionDef):
            continue
        for dec in node.decorator_list:
            call = dec if isinstance(dec, ast.Call) else None
            name = (call.func if call else dec)
            name = getattr(name, "id", getattr(name, "attr", ""))
            if name != "njit":
                continue
            inline = call is not None and any(
                k.arg == "inline" and getattr(k.value, "value", None) == "always"
                for k in call.keywords)
            if not inline:
                yield node


def test_no_coupling_kernel_takes_more_than_about_twelve_arguments():
    offenders = []
    for path in sorted((ROOT / "plugins" / "coupling").rglob("*.py")):
        for fn in _kernels(path):
            n = len(fn.args.args) + len(fn.args.kwonlyargs)
            if n > MAX_ARGS:
                offenders.append(f"{path.relative_to(ROOT)}:{fn.lineno} {fn.name} ({n} arguments)")
    assert not offenders, "kernels with more than %d arguments:\n%s" % (MAX_ARGS, "\n".join(offenders))
