"""The public API: the names of ``seating_planner.__all__``, and a cheap import."""

import json
from pathlib import Path
import re
import subprocess
import sys

import pytest
import seating_planner
from seating_planner import errors, geometry, planner, scenario
from seating_planner.dynamics import model

ROOT = Path(__file__).resolve().parents[1]

EXPECTED = {
    planner: ['Planner', 'plan', 'PlanResult'],
    scenario: ['Scenario', 'load_scenario', 'scenario_from_dict'],
    model: ['Part', 'Fixel', 'Contact'],
    geometry: ['Boundary'],
    errors: ['SeatingPlannerError', 'InvalidInputError', 'ScenarioError', 'GeometryError',
             'DegenerateFixtureError', 'SolverError', 'NoPushRegionError'],
}


def test_all_lists_the_curated_names():
    assert sorted(seating_planner.__all__) == sorted(n for ns in EXPECTED.values() for n in ns)


@pytest.mark.parametrize('module, name', [(m, n) for m, ns in EXPECTED.items() for n in ns])
def test_public_name_is_the_defining_object(module, name):
    assert getattr(seating_planner, name) is getattr(module, name)


def test_unknown_name_is_an_attribute_error():
    with pytest.raises(AttributeError, match='no attribute'):
        seating_planner.no_such_name  # noqa: B018


def test_star_import_gives_all():
    namespace = {}
    exec('from seating_planner import *', namespace)  # noqa: S102
    assert set(seating_planner.__all__) <= set(namespace)


def test_import_is_cheap():
    """``import seating_planner`` loads none of numpy, scipy, rclpy, matplotlib, mujoco."""
    probe = ('import json, sys; import seating_planner; '
             'print(json.dumps(sorted({m.split(".")[0] for m in sys.modules})))')
    out = subprocess.run([sys.executable, '-c', probe], cwd=ROOT, check=True,
                         capture_output=True, text=True, timeout=120)
    loaded = set(json.loads(out.stdout.strip().splitlines()[-1]))
    assert 'seating_planner' in loaded
    assert not loaded & {'numpy', 'scipy', 'rclpy', 'matplotlib', 'mujoco', 'osqp'}


def test_readme_python_example_runs(capsys, monkeypatch):
    """The README's Python example runs as written, from the repository root."""
    text = (ROOT / 'README.md').read_text()
    blocks = re.findall(r'```python\n(.*?)```', text, re.S)
    assert len(blocks) == 1
    monkeypatch.chdir(ROOT)
    exec(compile(blocks[0], 'README.md', 'exec'), {})  # noqa: S102
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 2 and lines[0].startswith('ok ')
