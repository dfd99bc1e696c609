"""MaSzyna telemetry packets, the gradient cue, the live speed and the live twin stepper."""

import math
import struct
import threading

import numpy as np
import pytest

from cabsim.cueing import GRAVITY
from cabsim.io.scenario_file import load_scenario
from cabsim.paths import SCENARIOS_DIR
from cabsim.realtime.live_twin import LiveSpeed, LiveTwinStepper, ScenarioSpeed
from cabsim.realtime.maszyna import TelemetryReceiver, decode, encode, gradient_force, replay
from cabsim.track.inputs import build_inputs
from cabsim.track.speed import SpeedProfile


def test_packet_layout_by_hand():
    """12 little-endian float32: time, speed, vertical/forward/lateral [g], pitch/roll/yaw [deg], yaw rate."""
    raw = struct.pack("<12f", 12.5, -8.0, 1.0, 0.125, -0.25, 2.0, -1.0, 90.0, 0.01, 1.0, 0.0, 0.0)
    t = decode(raw)
    assert t.sim_time == 12.5 and t.speed == -8.0 and t.direction == -1 and not t.standing
    assert t.accel_g == (0.125, -0.25, 1.0)
    assert t.pitch == pytest.approx(math.radians(2.0)) and t.yaw == pytest.approx(math.pi / 2)
    assert t.yaw_rate == pytest.approx(0.01)
    assert encode(12.5, -8.0, forward_g=0.125, lateral_g=-0.25, pitch=math.radians(2.0),
                  roll=math.radians(-1.0), yaw=math.pi / 2, yaw_rate=0.01) == raw
    assert decode(encode(0.0, 0.01)).standing
    with pytest.raises(ValueError, match="48"):
        decode(raw[:44])


def test_gradient_force_by_hand():
    """Climbing 1 % (MaSzyna pitch = -atan 0.01): f_x = g sin(theta) = 0.0981 m/s^2."""
    f = gradient_force(-math.atan(0.01))
    assert f[0] == pytest.approx(GRAVITY * 0.01 / math.sqrt(1.0001), rel=1e-12)
    assert f[1] == 0.0 and f[2] == pytest.approx(GRAVITY * (1 / math.sqrt(1.0001) - 1), rel=1e-9)


def test_replay_reaches_receiver_with_gap():
    rx = TelemetryReceiver("127.0.0.1", 0, timeout_s=0.2)
    got = []
    stop = threading.Event()

    def collect():
        while not stop.is_set():
            before = rx.packets
            packet = rx.poll()
            if rx.packets > before:
                got.append(packet)
            stop.wait(0.002)

    th = threading.Thread(target=collect, daemon=True)
    th.start()
    sent = replay("127.0.0.1", rx.address[1], [(0.0, 0.0), (1.0, 10.0)], duration=1.0, update_s=0.02,
                  gaps=[(0.4, 0.6)])
    stop.wait(0.1)
    stop.set()
    th.join(2.0)
    rx.close()
    assert sent == 51 - 10  # 0 .. 1 s every 20 ms, none in [0.4, 0.6)
    assert rx.packets == sent and rx.invalid == 0
    assert got[-1].speed == pytest.approx(10.0, abs=1e-6)


def test_live_speed_follows_target_by_hand():
    """a = clip((v* - v)/tau, +-a_max) per block; distance is the exact integral."""
    sp = LiveSpeed(0.0, tau=1.0, max_acceleration=1.2)
    sp.target = 20.0
    sp.begin_block(0.0)
    t = np.array([0.0, 0.1, 0.256])
    np.testing.assert_allclose(sp.speed(t), 1.2 * t)
    np.testing.assert_allclose(sp.distance(t), 0.6 * t * t)
    sp.begin_block(0.256)
    assert sp.acceleration(np.array([0.3]))[0] == 1.2
    sp.target = 0.0
    sp.begin_block(1.0)  # v = 1.2 m/s: a = -1.2, stops at 2 s and stays
    np.testing.assert_allclose(sp.speed(np.array([1.5, 2.0, 3.0])), [0.6, 0.0, 0.0], atol=1e-12)
    s_stop = sp.distance(np.array([2.0]))[0]
    assert sp.distance(np.array([5.0]))[0] == pytest.approx(s_stop)
    assert s_stop == pytest.approx(0.6 * 1.0 + 1.2 * 1.0 - 0.6 * 1.0)


def test_live_twin_matches_the_whole_run_stepper():
    """Block-wise inputs on the scenario's profile vs the whole-run precomputation, through a cant ramp.

    Different code paths (route tables from padded windows): tolerance 1e-6 m/s^2 and 1e-7 rad/s
    (measured 3e-7 and 2e-8). With the linear contact: the profile contact's iterative solves (rail
    deflection to 1e-7 m) are not smooth at that level, so two input paths 1e-9 apart part by 1e-4 m/s²
    once a wheel's solve takes another iteration; the inputs are what this compares.
    """
    from cabsim.track.adhesion import ContactSpec
    from cabsim.vehicle.twin import Twin

    sc = load_scenario(SCENARIOS_DIR / "default.toml")
    # starts in the transition: cant and curvature ramp
    sc = sc.replace(route=sc.route[1:], duration=0.6, contact=ContactSpec(model="linear"))
    twin = Twin.load()
    inputs = build_inputs(sc, twin.axle_positions)
    whole = twin.stepper(inputs)
    live = LiveTwinStepper(twin, sc, ScenarioSpeed(SpeedProfile(sc.speed)), len(inputs))
    df = dw = 0.0
    for k in range(len(inputs)):
        if k % 200 == 150:
            live.prepare()
        f, w = whole.step()
        f2, w2 = live.step()
        df, dw = max(df, np.abs(f - f2).max()), max(dw, np.abs(w - w2).max())
    whole.close()
    live.close()
    assert df < 1e-6 and dw < 1e-7
    assert np.any(np.asarray(inputs.cant_rate) != 0.0)
    np.testing.assert_allclose(live.clock().distance, inputs.distance, rtol=0, atol=1e-9)


def test_looped_route_covers_the_serve():
    """920 m at 22.22 m/s: a 60 s serve (+10 s) needs 1556 m, 2 laps; a live speed up to 160 km/h, 4 laps."""
    from cabsim.realtime.chain import looped_scenario
    from cabsim.track.route import Route

    sc = load_scenario(SCENARIOS_DIR / "default.toml")
    assert looped_scenario(sc, 20.0) is sc
    two = looped_scenario(sc, 60.0)
    assert len(two.route) == 2 * len(sc.route) and two.run_distance == pytest.approx(1840.0)
    assert len(looped_scenario(sc, 60.0, live=True).route) == 4 * len(sc.route)  # 3111 m / 920 m
    route = Route(two.route)
    joint = np.array([919.0, 920.0, 921.0])
    np.testing.assert_array_equal(route.curvature(joint), 0.0)  # straight on both sides of the joint
    np.testing.assert_array_equal(route.cant_angle(joint), 0.0)
