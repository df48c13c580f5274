"""Multi-step simulation with live contacts."""

import numpy as np
from problems import example2, rectangle_fixture, SCENARIOS
import pytest
from seating_planner.dynamics.model import build_model, Fixel, Part, problem_from_fixels
from seating_planner.dynamics.one_step import simulate_step
from seating_planner.dynamics.rigid_multistep import (
    fixel_state, fixels_from_problem, lcp_matrices, simulate_multistep)
from seating_planner.errors import InvalidInputError
from seating_planner.geometry import Boundary
from seating_planner.scenario import load_scenario
from seating_planner.sets.seating_set import compute_seating_set, MinEffortSolver


def rectangle_setup():
    part, fixels = rectangle_fixture()
    problem = problem_from_fixels(part, fixels, 1.0)
    model = build_model(problem)
    s = compute_seating_set(problem, model, stability=False).seating_set
    least = MinEffortSolver().solve(s, model.M).impulse
    return part, fixels, problem, model, s, least


def interior_impulses(s, least):
    """Impulses well inside the seating set (twice the apex and more)."""
    weights = [(1.0, 1.0, 1.0), (2.0, 2.0, 2.0), (2.0, 1.0, 2.0)]
    return [4.0 * least] + [s.apex + np.array(w) @ s.generators for w in weights]


def test_lcp_matrices_are_those_of_build_model():
    part, fixels, problem, model, _, _ = rectangle_setup()
    points = np.array([c.point for c in problem.contacts])
    normals = np.array([c.normal for c in problem.contacts])
    p = np.array([-0.5, -1.0, -0.3])
    B, b, w_n, w_f = lcp_matrices(part.mass_matrix, points, normals, model.mu, model.psi,
                                  model.nu, model.h, p)
    np.testing.assert_array_equal(B, model.B)
    np.testing.assert_array_equal(b, model.b(p))
    np.testing.assert_array_equal(w_n, model.W_n)
    np.testing.assert_array_equal(w_f, model.W_f)


@pytest.mark.parametrize('profile', ['constant', 'impulse'])
def test_one_substep_is_simulate_step(profile):
    part, fixels, problem, _, s, least = rectangle_setup()
    for p in [least, *interior_impulses(s, least), np.array([0.3, -0.2, 0.1])]:
        step = simulate_step(problem, p)
        result = simulate_multistep(part, fixels, p, 1.0, 1, profile=profile)
        np.testing.assert_allclose(result.final_pose, step.q_next, atol=1e-12)
        np.testing.assert_allclose(result.velocities[-1], step.nu_next, atol=1e-12)
        np.testing.assert_allclose(result.normal_impulses[0], step.p_n, atol=1e-12)
        assert result.poses.shape == (2, 3) and result.gaps.shape == (2, 3)


def test_interior_impulses_seat_under_a_constant_push():
    part, fixels, _, _, s, least = rectangle_setup()
    for p in interior_impulses(s, least):
        result = simulate_multistep(part, fixels, p, 1.0, 100)
        assert result.seated, (p, result.final_gaps)
        assert np.all(np.abs(result.final_gaps) <= result.tol)
        np.testing.assert_allclose(result.velocities[-1], 0.0, atol=1e-6)
        assert result.max_penetration < 1e-4
    fine = simulate_multistep(part, fixels, interior_impulses(s, least)[1], 1.0, 200)
    assert fine.seated


def test_least_effort_push_travels_half_way_under_a_constant_force():
    """The one-step model moves the part h M^-1 p; a constant force p/h only about half that."""
    part, fixels, problem, _, _, least = rectangle_setup()
    n = 50
    result = simulate_multistep(part, fixels, least, 1.0, n)
    assert not result.seated
    psi = np.array([c.gap for c in problem.contacts])
    # Free flight: the gaps close by the fraction (N + 1) / (2 N) of what one step predicts.
    np.testing.assert_allclose(result.final_gaps, psi * (n - 1) / (2 * n), rtol=0.05)
    assert np.all(result.normal_impulses == 0.0)


def test_least_effort_blow_closes_the_gaps_to_the_linearisation_error():
    part, fixels, _, _, _, least = rectangle_setup()
    result = simulate_multistep(part, fixels, least, 1.0, 50, profile='impulse')
    size = part.boundary.scale
    # Not within the default 1e-4 of the part size: the one-step gaps are linearised
    # (the rotation of 0.02 rad leaves about 2e-4 m)...
    assert not result.seated
    # ...but within 1e-3 of it.
    assert simulate_multistep(part, fixels, least, 1.0, 50, profile='impulse',
                              tol=1e-3 * size).seated
    assert np.all(np.abs(result.final_gaps) < 5e-4)


def test_impulse_far_outside_the_set_does_not_seat():
    part, fixels, _, _, s, _ = rectangle_setup()
    for p in [np.array([1.0, 1.0, 0.0]), -5.0 * s.apex, np.array([-3.0, 0.5, 2.0])]:
        assert s.margin(p) < -0.1
        result = simulate_multistep(part, fixels, p, 1.0, 40)
        assert not result.seated


def test_a_fixel_ray_that_misses_contributes_no_contact():
    part, fixels, _, _, _, _ = rectangle_setup()
    # Thrown upwards: the left fixel's ray (y = 0) misses once the part is above it.
    result = simulate_multistep(part, fixels, (0.0, 3.0, 0.0), 1.0, 20, profile='impulse')
    assert not result.seated
    assert np.isnan(result.final_gaps[0])
    assert np.all(np.isfinite(result.gaps[0]))
    assert np.all(result.normal_impulses[np.isnan(result.gaps[:-1])] == 0.0)


def test_fixel_state_reports_penetration_and_misses():
    part, fixels = rectangle_fixture(pose=(0.0, 0.0, 0.0))
    boundary = part.boundary
    state = fixel_state(boundary, (-0.001, -0.002, 0.0), fixels)
    np.testing.assert_allclose(state.gaps, [-0.001, -0.002, -0.002], atol=1e-12)
    # The boundary point just behind each fixel, from the centre of mass.
    np.testing.assert_allclose(state.r, [[-1.0, 0.002], [0.001, -1.0], [1.001, -1.0]],
                               atol=1e-9)
    deep = fixel_state(boundary, (-0.2, 0.0, 0.0), fixels)
    assert deep.gaps[0] == pytest.approx(-0.2)
    missed = fixel_state(boundary, (0.0, 1.5, 0.0), fixels)
    assert not missed.hit[0] and np.isnan(missed.gaps[0]) and missed.hit[1:].all()


def test_fixels_from_the_example2_scenario():
    scenario = load_scenario(SCENARIOS / 'paper_example2.yaml')
    fixels = fixels_from_problem(scenario.problem)
    np.testing.assert_allclose([f.position for f in fixels],
                               [[-1.1, 0.0], [0.0, -1.05], [1.0, -1.2]], atol=1e-12)
    state = fixel_state(scenario.problem.part.boundary, scenario.problem.part.pose, fixels)
    np.testing.assert_allclose(state.gaps, [0.10, 0.05, 0.20], atol=1e-12)
    with pytest.raises(Exception):
        fixels_from_problem(example2())   # no boundary


def test_invalid_arguments_are_rejected():
    part, fixels = rectangle_fixture()
    with pytest.raises(InvalidInputError):
        simulate_multistep(part, fixels, (0, 0, 0), 1.0, 0)
    with pytest.raises(InvalidInputError):
        simulate_multistep(part, fixels, (0, 0, 0), 1.0, 5, profile='ramp')
    with pytest.raises(InvalidInputError):
        simulate_multistep(Part(1.0, None, (0.0, 0.0), 'point'), fixels, (0, 0), 1.0, 5)
    with pytest.raises(InvalidInputError):
        simulate_multistep(part, [], (0, 0, 0), 1.0, 5)


def _tilted_square_on_one_fixel(theta: float):
    """Return a 2 x 2 square turned by theta, its bottom face on a fixel below the COM."""
    boundary = Boundary('polygon', [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])
    part = Part(mass=1.0, inertia=1.0, pose=(0.0, 0.0, theta), boundary=boundary)
    fixel = Fixel((0.0, -1.0 / np.cos(theta) - 1e-9), (0.0, 1.0), 0.0)
    return part, fixel


def test_surface_normal_lets_a_tilted_face_slide_off_the_fixel():
    """
    Frictionless, pushed down through the COM on a face tilted by theta.

    With the fixel's normal (+y, through the COM) the contact force cancels the
    push and the part stays at rest.  With the face's normal s = (-sin, cos)
    the contact force N s, r = (0, -1/cos) from the COM, and the contact's
    normal acceleration held at zero give (m = I = 1, push F = 1)
    N = cos / (1 + sin^2 / cos^2), a = (-N sin, N cos - 1), alpha = -N sin / cos:
    the part starts sliding down the face and turning.
    """
    theta, duration, steps = 0.1, 0.02, 40
    part, fixel = _tilted_square_on_one_fixel(theta)
    push = np.array([0.0, -1.0, 0.0]) * duration
    held = simulate_multistep(part, [fixel], push, duration, steps, profile='constant')
    np.testing.assert_allclose(held.velocities[-1], 0.0, atol=1e-9)
    slid = simulate_multistep(part, [fixel], push, duration, steps, profile='constant',
                              contact_normal='surface')
    c, s = np.cos(theta), np.sin(theta)
    n_force = c / (1.0 + s * s / (c * c))
    accel = np.array([-n_force * s, n_force * c - 1.0, -n_force * s / c])
    np.testing.assert_allclose(slid.velocities[-1], accel * duration, rtol=0.02, atol=1e-7)
    assert slid.velocities[-1][0] < -1e-4


def test_fixel_state_reports_the_surface_normal_at_the_contact():
    """The tilted square's bottom face has the inward normal R(theta) (0, 1) = (-sin, cos)."""
    for theta in (0.0, 0.1, -0.3):
        part, fixel = _tilted_square_on_one_fixel(theta)
        state = fixel_state(part.boundary, part.pose, [fixel])
        np.testing.assert_allclose(state.surface_normals[0], (-np.sin(theta), np.cos(theta)),
                                   atol=1e-12)


def test_contact_normal_choice_is_checked():
    part, fixel = _tilted_square_on_one_fixel(0.0)
    with pytest.raises(InvalidInputError) as info:
        simulate_multistep(part, [fixel], (0.0, -1.0, 0.0), 1.0, 2, contact_normal='sphere')
    assert info.value.field == 'contact_normal'
