"""The docking law (spft_drake.core.docking), against closed forms: the split by the line of action,
the regulation, the compliance about the pins' tips, the hand estimate and the jam."""

import math

import numpy as np
import pytest

from spft_drake.core.admittance import AdmittanceConfig, AdmittanceStepper
from spft_drake.core.docking import (
    STATE_HAND_AXIAL,
    STATE_PUSH,
    STATE_SLOW,
    STATE_TRAVEL,
    STATE_WRENCH,
    STATUS_CONTACT_COUPLE,
    STATUS_CONTACT_FORCE,
    STATUS_IN_CONTACT,
    STATUS_INSERTION_SPEED,
    STATUS_JAMMED,
    STATUS_LIMIT,
    STATUS_PUSH,
    STATUS_TRAVEL,
    DockingConfig,
    DockingGeometry,
    contact_free,
    docking_step,
    initial_state,
    split_wrench,
)
from spft_drake.core.kinematics import rotation_matrix
from spft_drake.multibody.mating import load_mating_fixture
from spft_drake.stations.machine import load_scenario, resolve_machine

DT = 0.005
HANDLE = np.array([0.4, 0.0, 0.35])


@pytest.fixture(scope="module")
def geometry():
    return DockingGeometry.of(load_mating_fixture(), HANDLE)


def hand(push, g):
    """A push along the axis through the handle, as [F; M at o1]."""
    F = push * g.axis
    return np.concatenate([F, np.cross(g.handle, F)])


def at(point, force, couple=(0.0, 0.0, 0.0)):
    """A force through ``point`` (and a couple), as [F; M at o1]."""
    F = np.asarray(force, dtype=float)
    return np.concatenate([F, np.cross(point, F) + np.asarray(couple, dtype=float)])


def settle(g, config, wrench, steps=400, state=None, pose=np.zeros(6)):
    s = initial_state() if state is None else state
    for _ in range(steps):
        s, twist, status = docking_step(s, wrench, pose, g, config, DT)
    return s, twist, status


def test_geometry_centre_is_the_mean_of_the_pin_tips():
    fixture = load_mating_fixture()
    g = DockingGeometry.of(fixture, HANDLE)
    tips = [np.asarray(p) + fixture.pin_length * fixture.axis for p in fixture.pins]
    np.testing.assert_allclose(g.centre, np.mean(tips, axis=0))
    np.testing.assert_allclose(g.axis, fixture.axis)


def test_split_recovers_a_contact_force_and_couple_beside_a_known_push(geometry):
    g = geometry
    F_c, M_c = np.array([-30.0, 12.0, -7.0]), np.array([1.5, -2.0, 0.5])
    wrench = hand(80.0, g) + at(g.centre, F_c, M_c)
    f, m = split_wrench(wrench, 80.0, g)
    np.testing.assert_allclose(f, F_c, atol=1e-12)
    np.testing.assert_allclose(m, M_c, atol=1e-12)


def test_a_push_through_the_handle_is_free_and_contact_at_the_pins_is_not(geometry):
    g, config = geometry, DockingConfig()
    assert contact_free(hand(120.0, g), g, config)
    # Across the axis at the pins: the force across it.
    assert not contact_free(hand(80.0, g) + at(g.centre, [0.0, 20.0, 0.0]), g, config)
    # Along the axis at the pins: only its moment about the handle, (c - h) x a F, tells it.
    lever = np.linalg.norm(np.cross(g.centre - g.handle, g.axis))
    seen = config.contact_moment_threshold / lever
    assert contact_free(hand(80.0, g) + at(g.centre, -0.8 * seen * g.axis), g, config)
    assert not contact_free(hand(80.0, g) + at(g.centre, -1.2 * seen * g.axis), g, config)


def test_free_insertion_moves_the_centre_along_the_axis_in_b(geometry):
    g, config = geometry, DockingConfig()
    pose = np.array([0.01, -0.02, 1.1, 0.02, -0.01, 0.03])
    _, twist, status = settle(g, config, hand(80.0, g), pose=pose)
    R = rotation_matrix(pose[3:])
    np.testing.assert_allclose(twist[:3], config.insertion_speed * (R @ g.axis), atol=1e-12)
    np.testing.assert_allclose(twist[3:], 0.0, atol=1e-15)
    assert status[STATUS_IN_CONTACT] == 0.0


def test_no_push_no_motion_and_a_pull_retracts(geometry):
    g, config = geometry, DockingConfig()
    _, twist, _ = settle(g, config, hand(0.5 * config.push_threshold, g))
    np.testing.assert_array_equal(twist, np.zeros(6))
    _, twist, _ = settle(g, config, hand(-2.0 * config.push_threshold, g))
    np.testing.assert_allclose(twist[:3], -config.insertion_speed * g.axis, atol=1e-12)


def touched(g, config, push=80.0):
    """The law after a contact-free approach, then a first touch: the push is held from here on."""
    s, _, _ = settle(g, config, hand(push, g))
    s, _, status = settle(g, config, hand(push, g) + at(g.centre, [0.0, 0.0, 30.0]), steps=40, state=s)
    assert status[STATUS_IN_CONTACT] == 1.0
    return s


def test_the_insertion_slows_to_rest_at_the_target_and_backs_off_past_the_relief_and_the_limit(geometry):
    # The scenario's target: past the relief level the 80 N push still out-pushes the contact.
    g, config = geometry, DockingConfig(contact_force_target=40.0)
    s = touched(g, config)
    k, target = config.insertion_gain, config.contact_force_target
    relief = 0.5 * (target + config.contact_force_limit)
    for force, speed in (
        (0.5 * target, min(config.contact_speed, k * 0.5 * target)),
        (target, 0.0),
        (0.5 * (target + relief), 0.0),  # between target and relief: hold, do not pull the pins out
        (relief + 10.0, max(-config.contact_speed, k * (target - relief - 10.0))),
        (config.contact_force_limit + 10.0, -config.insertion_speed),
    ):
        # A contact resisting along the axis at the pins' tips, 5 N across.
        contact = np.array([-force, 5.0, 0.0])
        contact *= force / np.linalg.norm(contact)
        state, _, status = settle(g, config, hand(80.0, g) + at(g.centre, contact), steps=60, state=s.copy())
        assert status[STATUS_CONTACT_FORCE] == pytest.approx(force, rel=1e-6)
        assert status[STATUS_INSERTION_SPEED] == pytest.approx(speed, abs=1e-12), force
        assert status[STATUS_LIMIT] == float(force > config.contact_force_limit)


def test_the_centre_yields_along_the_contact_force_across_the_axis_and_turns_along_its_couple(geometry):
    g, config = geometry, DockingConfig()
    s = touched(g, config)
    across, couple = np.array([0.0, 20.0, -10.0]), np.array([0.0, 3.0, -1.0])
    _, twist, _ = settle(g, config, hand(80.0, g) + at(g.centre, across, couple), steps=100, state=s)
    np.testing.assert_allclose(twist[1:3], config.lateral_gain * across[1:], rtol=1e-6)
    n = np.linalg.norm(couple)
    expected = couple / n * min(config.rotation_gain * (n - config.couple_deadband), config.max_angular_speed)
    np.testing.assert_allclose(twist[3:], expected, rtol=1e-6)
    slow = DockingConfig(rotation_gain=1e-3)
    _, twist, _ = settle(g, slow, hand(80.0, g) + at(g.centre, across, couple), steps=100, state=s)
    np.testing.assert_allclose(twist[3:], couple / n * 1e-3 * (n - slow.couple_deadband), rtol=1e-6)
    # Inside the deadband the couple turns nothing.
    small = couple / n * 0.5 * config.couple_deadband
    _, twist, _ = settle(g, config, hand(80.0, g) + at(g.centre, across, small), steps=100, state=s)
    np.testing.assert_array_equal(twist[3:], np.zeros(3))


def test_after_the_first_touch_the_push_is_held_against_axial_resistance_and_raised_by_evidence(geometry):
    g, config = geometry, DockingConfig()
    s = touched(g, config, push=80.0)
    assert s[STATE_PUSH] == pytest.approx(80.0, abs=0.5)
    # Axial resistance at the pins small enough to read as contact-free by the moment: still held.
    lever = np.linalg.norm(np.cross(g.centre - g.handle, g.axis))
    quiet = -0.5 * config.contact_moment_threshold / lever
    s2, _, status = settle(g, config, hand(80.0, g) + at(g.centre, quiet * g.axis), steps=1000, state=s.copy())
    assert s2[STATE_PUSH] == pytest.approx(s[STATE_PUSH], abs=1e-9)
    assert status[STATUS_CONTACT_FORCE] == pytest.approx(-quiet, rel=1e-3)
    # A harder push is a push: F.a above the held push cannot be contact.
    s3, _, _ = settle(g, config, hand(110.0, g), steps=1000, state=s.copy())
    assert s3[STATE_PUSH] == pytest.approx(110.0, abs=0.5)


def test_an_axial_contact_too_near_the_hands_line_to_show_a_moment_is_contact_and_holds_the_push(geometry):
    # A chamfer resisting along the axis at the pins: its moment about the handle is under the
    # threshold, so only the axial force falling short of the push tells it. The hand's estimate must
    # not follow the axial force down: the push it would miss reads as a couple (c - h) x a per newton.
    g, config = geometry, DockingConfig()
    lever = np.linalg.norm(np.cross(g.centre - g.handle, g.axis))
    resist = 0.8 * config.contact_moment_threshold / lever
    assert resist > config.contact_threshold
    wrench = hand(80.0, g) + at(g.centre, -resist * g.axis)
    assert contact_free(wrench, g, config)
    s, _, _ = settle(g, config, hand(80.0, g))
    s, twist, status = settle(g, config, wrench, steps=1000, state=s)
    assert status[STATUS_IN_CONTACT] == 1.0
    assert s[STATE_PUSH] == pytest.approx(80.0, abs=0.5)
    assert status[STATUS_CONTACT_FORCE] == pytest.approx(resist, abs=0.5)
    # The couple about the pins is the contact's (none), not the lever's share of a missed push.
    assert status[STATUS_CONTACT_COUPLE] < 0.05 * lever * resist
    np.testing.assert_array_equal(twist[3:], np.zeros(3))


def test_a_push_building_up_in_free_space_is_followed_at_once_and_turns_nothing(geometry):
    # The operator's ramp: a force along the axis through the handle more than the push is the hand's.
    # Tracked slowly, the push gathering read as a contact pulling the pins in, whose couple about the
    # tips, (c - h) x a per newton, tilted the component before it touched anything.
    g, config = geometry, DockingConfig()
    s, _, _ = settle(g, config, np.zeros(6), steps=50)
    for k in range(1, 61):
        s, twist, status = docking_step(s, hand(80.0 * min(1.0, k / 60), g), np.zeros(6), g, config, DT)
        assert status[STATUS_IN_CONTACT] == 0.0, k
        np.testing.assert_array_equal(twist[3:], np.zeros(3))
    s, twist, status = settle(g, config, hand(80.0, g), steps=20, state=s)
    assert s[STATE_PUSH] == pytest.approx(80.0, abs=0.5)
    assert status[STATUS_INSERTION_SPEED] == config.insertion_speed


def test_a_first_touch_along_the_axis_is_told_in_the_first_period(geometry):
    # The fast filter's shortfall: one period of a 30 N axial contact (the slow filter holds a sixth).
    g, config = geometry, DockingConfig()
    s, _, status = settle(g, config, hand(80.0, g))
    assert status[STATUS_IN_CONTACT] == 0.0
    s, _, status = docking_step(s, hand(80.0, g) + at(g.centre, -30.0 * g.axis), np.zeros(6), g, config, DT)
    assert status[STATUS_IN_CONTACT] == 1.0
    assert status[STATUS_INSERTION_SPEED] <= config.contact_speed


def test_letting_go_holds_still_and_after_hand_free_time_the_push_is_tracked_afresh(geometry):
    g, config = geometry, DockingConfig()
    s = touched(g, config)
    steps = math.ceil(config.hand_free_time / DT)
    # Let go: nothing at all in the wrench. Within hand_free_time the held push reads as a contact,
    # which holds the pins where they are (never forwards).
    s, twist, status = settle(g, config, np.zeros(6), steps=steps - 5, state=s)
    assert s[STATE_PUSH] == pytest.approx(80.0, abs=0.5)
    assert status[STATUS_INSERTION_SPEED] <= 0.0
    # (The slow filter falls under the thresholds within 0.2 s.)
    s, twist, status = settle(g, config, np.zeros(6), steps=5 + math.ceil(0.2 / DT), state=s)
    assert s[STATE_PUSH] == pytest.approx(0.0, abs=1e-6)
    assert status[STATUS_IN_CONTACT] == 0.0 and status[STATUS_JAMMED] == 0.0
    np.testing.assert_array_equal(twist, np.zeros(6))
    # A new push is tracked afresh and inserts.
    s, twist, status = settle(g, config, hand(60.0, g), steps=2 * steps, state=s)
    assert s[STATE_PUSH] == pytest.approx(60.0, abs=1.0)
    assert status[STATUS_INSERTION_SPEED] == config.insertion_speed


def test_a_stall_in_contact_jams_backs_off_and_a_pull_clears_it(geometry):
    g, config = geometry, DockingConfig(jam_time=0.5)
    s = touched(g, config)
    s, _, _ = settle(g, config, hand(80.0, g), steps=100, state=s)  # free again: the stall timer restarts
    stuck = hand(80.0, g) + at(g.centre, -config.contact_force_target * g.axis)
    steps = math.ceil(config.jam_time / DT)
    s, _, status = settle(g, config, stuck, steps=steps - 10, state=s)
    assert status[STATUS_JAMMED] == 0.0
    s, _, status = settle(g, config, stuck, steps=20, state=s)
    assert status[STATUS_JAMMED] == 1.0
    # Jammed: backs off while loaded, never forwards.
    assert status[STATUS_INSERTION_SPEED] == -config.contact_speed
    # Unloaded (the push alone), it holds: no further back, no forwards.
    s, _, status = settle(g, config, hand(80.0, g), steps=50, state=s)
    assert status[STATUS_JAMMED] == 1.0 and status[STATUS_INSERTION_SPEED] == 0.0
    s, _, status = settle(g, config, hand(-2.0 * config.push_threshold, g), steps=30, state=s)
    assert status[STATUS_JAMMED] == 0.0


@pytest.mark.parametrize("over", [10.0, 30.0])
def test_a_stall_above_the_relief_level_jams_though_the_law_backs_off(geometry, over):
    # Past the relief level the law backs off; a backing off is no insertion: still a jam in jam_time.
    g, config = geometry, DockingConfig(jam_time=0.5)
    s = touched(g, config)
    s, _, _ = settle(g, config, hand(80.0, g), steps=100, state=s)
    relief = 0.5 * (config.contact_force_target + config.contact_force_limit)
    # Mostly across the axis (a pin against a bore's side), so that the hand still out-pushes it axially.
    across = np.cross(g.axis, [1.0, 0.0, 0.0] if abs(g.axis[0]) < 0.9 else [0.0, 1.0, 0.0])
    across /= np.linalg.norm(across)
    force = min(relief + over, config.contact_force_limit - 1.0)
    axial = 30.0
    stuck = hand(80.0, g) + at(g.centre, -axial * g.axis + math.sqrt(force**2 - axial**2) * across)
    steps = math.ceil(config.jam_time / DT)
    s, _, status = settle(g, config, stuck, steps=steps - 10, state=s)
    assert status[STATUS_JAMMED] == 0.0 and status[STATUS_INSERTION_SPEED] < 0.0  # backing off
    s, _, status = settle(g, config, stuck, steps=20, state=s)
    assert status[STATUS_JAMMED] == 1.0


def test_a_non_finite_wrench_asks_for_rest_and_keeps_the_state(geometry):
    g, config = geometry, DockingConfig()
    s = touched(g, config)
    bad = hand(80.0, g)
    bad[2] = math.nan
    s2, twist, _ = docking_step(s, bad, np.zeros(6), g, config, DT)
    np.testing.assert_array_equal(twist, np.zeros(6))
    np.testing.assert_array_equal(s2, s)


def test_the_status_reports_the_push_the_travel_and_the_jam_and_keeps_them_through_a_bad_sample(geometry):
    g, config = geometry, DockingConfig(jam_time=0.5)
    s, travel = initial_state(), 0.0
    for k in range(300):
        s, _, status = docking_step(s, hand(min(80.0, k), g), np.zeros(6), g, config, DT)
        travel += status[STATUS_INSERTION_SPEED] * DT
        assert status[STATUS_PUSH] == s[STATE_PUSH] and status[STATUS_JAMMED] == 0.0 and status[STATUS_LIMIT] == 0.0
        assert status[STATUS_TRAVEL] == pytest.approx(travel, abs=1e-15)
    assert status[STATUS_PUSH] == pytest.approx(80.0, abs=1e-3) and travel > 0.5 * 1.5 * config.insertion_speed
    stuck = hand(80.0, g) + at(g.centre, -config.contact_force_target * g.axis)
    for _ in range(200):
        s, _, status = docking_step(s, stuck, np.zeros(6), g, config, DT)
        travel += status[STATUS_INSERTION_SPEED] * DT
    assert status[STATUS_JAMMED] == 1.0 and status[STATUS_TRAVEL] == pytest.approx(travel, abs=1e-15)
    bad = hand(80.0, g)
    bad[4] = math.inf
    _, _, kept = docking_step(s, bad, np.zeros(6), g, config, DT)
    assert kept[STATUS_JAMMED] == 1.0 and kept[STATUS_TRAVEL] == s[STATE_TRAVEL] != 0.0
    side = np.cross(g.axis, [0.0, 0.0, 1.0] if abs(g.axis[2]) < 0.9 else [1.0, 0.0, 0.0])
    over = hand(80.0, g) + at(g.centre, (config.contact_force_limit + 20.0) * side / np.linalg.norm(side))
    _, _, status = settle(g, config, over, steps=60, state=s)
    assert status[STATUS_LIMIT] == 1.0


@pytest.mark.parametrize("tau", [0.0, 0.005, 1.0])
def test_the_two_filters_start_at_the_first_sample_and_follow_their_time_constants(geometry, tau):
    g = geometry
    config = DockingConfig(filter_time_constant=tau, detect_time_constant=2 * tau)
    w1, w2 = hand(40.0, g), hand(40.0, g) + at(g.centre, [3.0, -2.0, 1.0])
    s, _, _ = docking_step(initial_state(), w1, np.zeros(6), g, config, DT)
    np.testing.assert_array_equal(s[STATE_WRENCH], w1)
    np.testing.assert_array_equal(s[STATE_SLOW], w1)
    s, _, _ = docking_step(s, w2, np.zeros(6), g, config, DT)
    for index, t in ((STATE_WRENCH, tau), (STATE_SLOW, 2 * tau)):
        gain = 1.0 if t == 0.0 else 1.0 - math.exp(-DT / t)
        np.testing.assert_allclose(s[index], w1 + gain * (w2 - w1), rtol=1e-12, atol=1e-12)


def test_a_hand_easing_off_in_free_space_is_followed_once_contact_free_for_hand_free_time(geometry):
    # Below the push threshold a brief contact does not count as a touch: the push is then tracked.
    g, config = geometry, DockingConfig()
    s, _, _ = settle(g, config, hand(25.0, g))
    s, _, status = settle(g, config, hand(25.0, g) + at(g.centre, [0.0, 60.0, 0.0]), steps=10, state=s)
    assert status[STATUS_IN_CONTACT] == 1.0
    # The hand eases off by less than the contact threshold: contact-free, and the push held ...
    steps = round(config.hand_free_time / DT)
    s, _, status = settle(g, config, hand(20.0, g), steps=steps - 20, state=s)
    assert status[STATUS_PUSH] == pytest.approx(25.0, abs=0.05)
    # ... until it has been so for hand_free_time; then it follows the hand's slow estimate down.
    s, _, status = settle(g, config, hand(20.0, g), steps=steps, state=s)
    assert status[STATUS_PUSH] == s[STATE_HAND_AXIAL] and 20.0 < status[STATUS_PUSH] < 21.5
    # And a steady push is held steady (the slow estimate never pulls it below the axial force).
    s, _, _ = settle(g, config, hand(60.0, g), steps=steps, state=s)
    pushes = []
    for _ in range(50):
        s, _, status = docking_step(s, hand(60.0, g), np.zeros(6), g, config, DT)
        pushes.append(status[STATUS_PUSH])
    assert max(pushes) - min(pushes) < 1e-9 and pushes[-1] == pytest.approx(60.0)


def test_after_a_touch_the_push_is_held_while_free_and_after_a_pull_back_a_new_one_is_followed_at_once(geometry):
    g, config = geometry, DockingConfig()
    s = touched(g, config)
    # Free again, the hand easing off a little for longer than hand_free_time: the push is held.
    s, _, status = settle(g, config, hand(70.0, g), steps=round(2.5 * config.hand_free_time / DT), state=s)
    assert status[STATUS_PUSH] == pytest.approx(80.0, abs=0.05)
    # Touched, a harder push is raised only by the slow evidence; pulled back, it is followed at once.
    _, _, status = settle(g, config, hand(100.0, g), steps=40, state=s)
    assert status[STATUS_PUSH] < 90.0
    s, _, _ = settle(g, config, hand(-40.0, g), steps=20, state=s)
    s, _, status = settle(g, config, hand(100.0, g), steps=40, state=s)
    assert status[STATUS_PUSH] == pytest.approx(100.0, abs=0.5)


def test_a_couple_at_the_pins_alone_is_contact(geometry):
    g, config = geometry, DockingConfig()
    s, _, _ = settle(g, config, hand(80.0, g))
    couple = (
        2.0
        * config.contact_moment_threshold
        * np.cross(g.axis, [0.0, 0.0, 1.0] if abs(g.axis[2]) < 0.9 else [1.0, 0.0, 0.0])
    )
    _, twist, status = settle(g, config, hand(80.0, g) + at(g.centre, np.zeros(3), couple), steps=60, state=s)
    assert status[STATUS_IN_CONTACT] == 1.0 and status[STATUS_CONTACT_FORCE] < config.contact_threshold
    assert np.linalg.norm(twist[3:]) > 0.0


def test_the_lateral_yield_is_across_the_axis_whatever_the_axial_part_of_the_contact(geometry):
    g, config = geometry, DockingConfig()
    s = touched(g, config)
    side = np.cross(g.axis, [0.0, 0.0, 1.0] if abs(g.axis[2]) < 0.9 else [1.0, 0.0, 0.0])
    side /= np.linalg.norm(side)
    _, twist, status = settle(g, config, hand(80.0, g) + at(g.centre, 20.0 * side - 30.0 * g.axis), steps=60, state=s)
    lateral = twist[:3] - status[STATUS_INSERTION_SPEED] * g.axis  # pose at home: B and P coincide
    np.testing.assert_allclose(lateral, config.lateral_gain * 20.0 * side, rtol=1e-3, atol=1e-12)


def test_a_second_jam_takes_jam_time_again_and_progress_in_contact_is_no_jam(geometry):
    g, config = geometry, DockingConfig(jam_time=0.5)
    s = touched(g, config)
    s, _, _ = settle(g, config, hand(80.0, g), steps=100, state=s)
    stuck = hand(80.0, g) + at(g.centre, -config.contact_force_target * g.axis)

    def steps_to_jam(s):
        for k in range(1, 400):
            s, _, status = docking_step(s, stuck, np.zeros(6), g, config, DT)
            if status[STATUS_JAMMED]:
                return k, s
        return None, s

    first, s = steps_to_jam(s)
    s, _, status = settle(g, config, hand(-2.0 * config.push_threshold, g), steps=30, state=s)
    assert status[STATUS_JAMMED] == 0.0
    s, _, _ = settle(g, config, hand(80.0, g), steps=100, state=s)
    second, s = steps_to_jam(s)
    assert first is not None and second is not None and abs(second - first) <= 2
    # A contact light enough to insert against (across the axis, below the target) makes progress.
    s, _, status = settle(g, config, hand(-2.0 * config.push_threshold, g), steps=30, state=s)
    s, _, _ = settle(g, config, hand(80.0, g), steps=100, state=s)
    side = np.cross(g.axis, [0.0, 0.0, 1.0] if abs(g.axis[2]) < 0.9 else [1.0, 0.0, 0.0])
    rubbing = hand(80.0, g) + at(g.centre, 20.0 * side / np.linalg.norm(side))
    start = s[STATE_TRAVEL]
    s, _, status = settle(g, config, rubbing, steps=round(4 * config.jam_time / DT), state=s)
    assert status[STATUS_IN_CONTACT] == 1.0 and status[STATUS_JAMMED] == 0.0
    assert status[STATUS_TRAVEL] - start > 4 * config.jam_progress
    # Progress stopping there (the pins stuck at the bore's end) is a jam in jam_time.
    k, _ = steps_to_jam(s)
    assert k is not None and abs(k - first) <= round(0.25 * config.jam_time / DT)


def test_config_refuses_a_target_above_the_limit():
    with pytest.raises(ValueError, match="contact_force_target"):
        DockingConfig(contact_force_target=200.0).validate()
    with pytest.raises(ValueError, match="contact_threshold"):
        DockingConfig(contact_threshold=80.0).validate()
    # Equal is not below.
    with pytest.raises(ValueError, match="contact_force_target"):
        DockingConfig(contact_force_target=150.0).validate()
    with pytest.raises(ValueError, match="contact_threshold"):
        DockingConfig(contact_threshold=60.0).validate()


def test_a_turn_asked_about_a_centre_keeps_the_centre_still_while_omega_gathers_speed():
    geometry = resolve_machine(load_scenario()).nominal
    stepper = AdmittanceStepper(geometry, DT, AdmittanceConfig(max_angular_acceleration=0.05))
    centre = np.array([0.56, 0.08, 0.49])
    q = geometry.home_pose.copy()
    velocity = [0.0] * 6
    start = q[:3] + rotation_matrix(q[3:]) @ centre
    for _ in range(40):
        q, v, _, _ = stepper.step_twist(q, velocity, [0.0, 0.0, 0.0, 0.0, 0.004, -0.003], centre)
        velocity = v.tolist()
    # omega reached its target at the acceleration limit; the centre moved only to second order.
    np.testing.assert_allclose(velocity[3:], [0.0, 0.004, -0.003], atol=1e-12)
    moved = q[:3] + rotation_matrix(q[3:]) @ centre - start
    turned = 40 * DT * 0.005
    assert np.linalg.norm(moved) < 0.6 * np.linalg.norm(centre) * turned**2
    assert np.linalg.norm(q[:3] - geometry.home_pose[:3]) > 100 * np.linalg.norm(moved)


def test_a_couple_about_the_insertion_axis_turns_at_the_roll_gain(geometry):
    # About the axis the two pins' contacts act across their spacing: far stiffer than a tilt.
    g, config = geometry, DockingConfig()
    s = touched(g, config)
    across, couple = np.array([0.0, 20.0, -10.0]), 6.0 * g.axis
    _, twist, _ = settle(g, config, hand(80.0, g) + at(g.centre, across, couple), steps=100, state=s)
    np.testing.assert_allclose(
        twist[3:], config.roll_gain * (6.0 - config.couple_deadband) * g.axis, rtol=1e-6, atol=1e-15
    )
    assert config.roll_gain < 0.1 * config.rotation_gain
