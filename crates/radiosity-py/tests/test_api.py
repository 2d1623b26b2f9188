"""The package's surface: version, defaults shared with the command line, type stubs
that match the extension, docstrings that state defaults and units."""

import ast
import inspect
import pathlib
import re

import pytest

import radiosity as rad
from conftest import REPO, run_cli

STUBS = pathlib.Path(rad.__file__).with_name("_radiosity.pyi")


def test_version_is_the_workspace_version():
    """__version__ is the Cargo workspace's version."""
    text = (REPO / "Cargo.toml").read_text()
    m = re.search(r'\[workspace\.package\][^\[]*?version\s*=\s*"([^"]+)"', text, re.S)
    assert m and rad.__version__ == m.group(1)


def test_package_ships_stubs_and_py_typed():
    """The installed package has its type stubs and the py.typed marker."""
    assert STUBS.is_file()
    assert STUBS.with_name("py.typed").is_file()


def stub_functions():
    """name -> list of parameter names, for the stubs' functions and methods."""
    tree = ast.parse(STUBS.read_text())
    out = {}
    for node in tree.body:
        if isinstance(node, ast.FunctionDef):
            out[node.name] = node
        elif isinstance(node, ast.ClassDef):
            for item in node.body:
                if isinstance(item, ast.FunctionDef):
                    out[f"{node.name}.{item.name}"] = item
    return out


def params(fn):
    a = fn.args
    names = [p.arg for p in a.posonlyargs + a.args + a.kwonlyargs]
    return [n for n in names if n not in ("self", "cls")]


@pytest.mark.parametrize(
    "name",
    ["load", "cornell_box", "solve", "load_solution", "render", "view_factors",
     "Scene.from_arrays", "Solution.summary", "Solution.save", "Solver.__init__",
     "Solver.step", "Solver.solution", "form_factors", "form_factor_key",
     "Scene.with_materials"],
)
def test_stubs_match_the_extension(name):
    """Each stub lists the parameters the extension takes, in order."""
    stub = stub_functions()[name]
    if name == "Solver.__init__":
        obj = rad.Solver
    elif "." in name:
        cls, meth = name.split(".")
        obj = getattr(getattr(rad, cls), meth)
    else:
        obj = getattr(rad, name)
    runtime = [p for p in inspect.signature(obj).parameters if p not in ("self", "cls")]
    assert params(stub) == runtime


def spellings(v):
    """How a default may be written in a docstring."""
    out = {str(v), f"{v:g}" if isinstance(v, float) else str(v)}
    if isinstance(v, float) and v != 0 and abs(v) < 1e-3:
        out.add(f"{v:.0e}".replace("e-0", "e-"))
    if isinstance(v, int) and v >= 10000:
        out.add(f"{v:,}".replace(",", " "))
    if isinstance(v, float) and v.is_integer():
        out.add(str(int(v)))
    return out


@pytest.mark.parametrize(
    "fn, arg, key",
    [
        ("solve", "elements", "elements"),
        ("solve", "tolerance", "tolerance"),
        ("solve", "hemicube_res", "hemicube_res"),
        ("solve", "hemicubes_per_axis", "hemicubes_per_axis"),
        ("solve", "near_field", "near_field"),
        ("solve", "rays_per_pair", "rays_per_pair"),
        ("solve", "seed", "seed"),
        ("solve", "memory_budget", "memory_budget"),
        ("solve", "solver", "hierarchical_above_elements"),
        ("solve", "solver", "hierarchical_above_faces"),
        ("solve", "threads", "max_threads"),
        ("render", "width", "width"),
        ("render", "height", "height"),
        ("render", "samples", "samples"),
        ("render", "shadow_samples", "shadow_samples"),
        ("render", "indirect_samples", "indirect_samples"),
        ("render", "gather_resolution", "gather_resolution"),
        ("render", "edge_samples", "edge_samples"),
        ("view_factors", "tolerance", "view_factor_tolerance"),
        ("view_factors", "visibility_error", "visibility_error"),
        ("view_factors", "max_rays", "max_rays"),
    ],
)
def test_docstrings_state_the_engines_defaults(fn, arg, key):
    """The docstring's entry for each argument states the default the engine uses
    (DEFAULTS, read from the library), so that the two cannot drift apart silently."""
    doc = getattr(rad, fn).__doc__
    m = re.search(rf"^\s+{arg}: (.*?)(?=^\s+\w+: |^\s*$)", doc, re.M | re.S)
    assert m, f"{fn} documents no {arg}"
    entry = " ".join(m.group(1).split())
    assert any(s in entry for s in spellings(rad.DEFAULTS[key])), (entry, rad.DEFAULTS[key])


def test_docstrings_state_units():
    """The main entry points say their units."""
    assert "W/m²" in rad.solve.__doc__ or "W/m²" in rad.Solution.radiosity.__doc__
    assert "W/(m² sr)" in rad.render.__doc__
    assert "metres" in rad.Scene.from_arrays.__doc__
    assert "W/m²" in rad.Solution.radiosity.__doc__
    assert "m²" in rad.Solution.area.__doc__
    assert "lux" in rad.Solution.illuminance.__doc__


def cli_defaults(cli, command):
    """--flag -> default, from `radiosity COMMAND --help`."""
    text = run_cli(cli, command, "--help").stdout
    out = {}
    flag = None
    for line in text.splitlines():
        m = re.match(r"\s+(?:-\w, )?--([\w-]+)", line)
        if m:
            flag = m.group(1)
        d = re.search(r"\[default: ([^\]]+)\]", line)
        if d and flag:
            out[flag] = d.group(1)
    return out


def test_defaults_are_the_cli_defaults(cli):
    """The command line's help shows the same defaults as DEFAULTS for every flag both
    have."""
    render = cli_defaults(cli, "render")
    # The image size defaults to the camera's film, else 512: the help says so in words.
    render_help = " ".join(run_cli(cli, "render", "--help").stdout.split())
    for key in ["width", "height"]:
        assert f"else {rad.DEFAULTS[key]}" in render_help, key
    # The PNG exposure is automatic in both (the lit surfaces' log-average luminance to
    # the key), which test_render checks pixel for pixel.
    assert rad.DEFAULTS["exposure"] == "auto" and "Default: automatic" in render_help
    assert f"to {rad.DEFAULTS['auto_exposure_key']}" in render_help
    for flag, key in [("samples", "samples"),
                      ("shadow-samples", "shadow_samples"),
                      ("indirect-samples", "indirect_samples"),
                      ("gather-resolution", "gather_resolution"),
                      ("edge-samples", "edge_samples"),
                      ("tone-map", "tone_map")]:
        assert render[flag] in spellings(rad.DEFAULTS[key]) or render[flag] == str(
            rad.DEFAULTS[key]), flag
    vf = cli_defaults(cli, "viewfactors")
    assert float(vf["tolerance"]) == rad.DEFAULTS["view_factor_tolerance"]
    assert float(vf["visibility-error"]) == rad.DEFAULTS["visibility_error"]
    assert int(vf["max-rays"]) == rad.DEFAULTS["max_rays"]
    assert int(vf["seed"]) == rad.DEFAULTS["view_factor_seed"]
    solve_help = run_cli(cli, "solve", "--help").stdout
    assert f"Default {rad.DEFAULTS['elements']}" in solve_help
