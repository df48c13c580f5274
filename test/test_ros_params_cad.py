"""The node's part from a drawing: ``part.boundary.file``, ``.layer``, ``.units``, density."""

import numpy as np
from problems import ROOT, SCENARIOS
import pytest
from seating_planner.errors import InvalidInputError, ScenarioError
from seating_planner.input.cad import read_outline
from seating_planner.ros.params import DEFAULTS, descriptor, NodeConfig
from seating_planner.scenario import load_scenario

pytestmark = pytest.mark.ros

PARTS = ROOT / 'config' / 'parts'


def test_the_part_from_a_drawing_equals_the_scenarios():
    values = {**DEFAULTS, 'part.boundary.file': str(PARTS / 'l_bracket.dxf'),
              'part.boundary.layer': 'PART'}
    config = NodeConfig.from_values(values)
    twin = load_scenario(SCENARIOS / 'l_bracket.yaml').problem.part
    assert config.boundary.kind == twin.boundary.kind
    np.testing.assert_allclose(config.boundary.points, twin.boundary.points, atol=1e-12)
    assert config.mass == 1.0 and config.inertia == pytest.approx(0.78125 / 1.5, rel=1e-12)
    dense = NodeConfig.from_values({**values, 'part.density': 2.0})
    assert dense.mass == pytest.approx(3.0) and dense.inertia == pytest.approx(
        2 * 0.78125, rel=1e-12)
    metres = NodeConfig.from_values({**values, 'part.boundary.units': 'cm'})
    assert metres.boundary.scale == pytest.approx(10 * config.boundary.scale)
    drawn = read_outline(PARTS / 'fillet_plate.dxf', layer='PART', tolerance=1e-3)
    coarse = NodeConfig.from_values({**DEFAULTS, 'part.boundary.file': str(
        PARTS / 'fillet_plate.dxf'), 'part.boundary.layer': 'PART',
        'part.boundary.tolerance': 1e-3})
    assert coarse.boundary == drawn.boundary
    assert descriptor('part.boundary.file').description.startswith('DXF or SVG drawing')


@pytest.mark.parametrize('extra, error, text', [
    ({'part.boundary.file': '/nonexistent/part.dxf'}, ScenarioError,
     'part.boundary.file: cannot read /nonexistent/part.dxf: no such file'),
    ({'part.boundary.file': str(PARTS / 'l_bracket.dxf'), 'part.boundary.layer': 'X'},
     ScenarioError, "part.boundary.layer: unknown layer 'X'"),
    ({'part.density': 2.0}, InvalidInputError, 'part.density: needs part.boundary.file'),
    ({'part.boundary.file': str(PARTS / 'fillet_plate.dxf'), 'part.boundary.layer': 'PART',
      'part.boundary.tolerance': 1e-8, 'part.boundary.max_segments': 100},
     InvalidInputError, 'more than part.boundary.max_segments (100)'),
])
def test_bad_drawing_parameters_are_refused_with_the_field(extra, error, text):
    with pytest.raises(error) as info:
        NodeConfig.from_values({**DEFAULTS, **extra})
    assert text in str(info.value)
