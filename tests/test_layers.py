"""Layers: what an import loads, and the old import paths that keep working with a warning."""

import subprocess
import sys
import warnings

import pytest


def _modules_after(code):
    out = subprocess.run(
        [sys.executable, "-c", f"{code}\nimport sys\nprint(' '.join(sorted(sys.modules)))"],
        capture_output=True,
        text=True,
        check=True,
    )
    return set(out.stdout.split())


def test_importing_the_packages_loads_no_heavy_library():
    loaded = _modules_after("import finsler, systems, analysis")
    for heavy in ("cvxpy", "rerun", "matplotlib", "scipy.optimize", "tqdm", "dask"):
        assert heavy not in loaded, heavy


def test_the_command_help_loads_no_heavy_library():
    loaded = _modules_after(
        "import contextlib, io\nfrom analysis.app import cli\n"
        "with contextlib.redirect_stdout(io.StringIO()), contextlib.suppress(SystemExit):\n"
        "    cli.main(['--help'])"
    )
    for heavy in ("cvxpy", "rerun", "matplotlib", "scipy.optimize", "scipy.io", "tqdm"):
        assert heavy not in loaded, heavy


def test_every_exported_name_resolves():
    import analysis

    for name in analysis.__all__:
        assert getattr(analysis, name) is not None
    assert callable(analysis.motility)  # the function, not the submodule of the same name


@pytest.mark.parametrize(
    ("old", "new"),
    [
        ("analysis.plots", "analysis.output.plots"),
        ("analysis.recording", "analysis.output.recording"),
        ("analysis.cli", "analysis.app.cli"),
        ("analysis.config", "analysis.app.config"),
        ("analysis.conformance", "finsler.testing"),
        ("analysis.optimal.figures", "analysis.output.optimal_figures"),
        ("analysis.optimal.recording", "analysis.output.optimal_recording"),
        ("analysis.optimal.report", "analysis.app.optimal_report"),
        ("finsler._validation", "finsler.validation"),
    ],
)
def test_a_moved_module_is_its_new_module_with_a_warning(old, new):
    code = (
        "import importlib, warnings\n"
        "with warnings.catch_warnings(record=True) as w:\n"
        "    warnings.simplefilter('always')\n"
        f"    old = importlib.import_module('{old}')\n"
        f"assert old is importlib.import_module('{new}'), old\n"
        "assert any(issubclass(x.category, DeprecationWarning) for x in w), w\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_moved_names_warn_and_are_the_new_objects():
    import analysis
    import analysis.height
    import finsler.testing
    from analysis.output import height_plots

    with pytest.warns(DeprecationWarning, match="finsler.testing"):
        assert analysis.check_system is finsler.testing.check_system
    with pytest.warns(DeprecationWarning, match="height_plots"):
        assert analysis.height.plot_fan_maps is height_plots.plot_fan_maps
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(AttributeError, match="no attribute 'nonexistent'"):
            analysis.nonexistent  # noqa: B018
