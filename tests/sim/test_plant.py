"""The plant: energy conservation, stability with friction, sensors in the loop, the API."""

from __future__ import annotations

import numpy as np
import pytest

from mrm_common.errors import ModelError, ScenarioError
from mrm_common.scenario import scenario_from_dict
from mrm_sim.human import HandshakeIntention, HumanLimb
from mrm_sim.plant import Plant
from mrm_sim.scenario_plant import make_plant
from mrm_description.robot_spec import load_robot


@pytest.mark.parametrize("integrator,h", [("rk4", 0.5e-3), (None, 1e-3)])
@pytest.mark.parametrize("name,dq0", [("planar2", [1.0, -1.5]), ("chain3", [0.5, -0.8, 1.2])])
def test_energy_is_conserved_without_friction_and_input(name, dq0, integrator, h):
    """10 s at 1 kHz, RK4 with 2 substeps (the former default) and the default (imex, 1 substep):
    drift < 1e-6 of the kinetic energy scale."""
    kw = {} if integrator is None else {"integrator": integrator, "substeps": 2}
    p = Plant(load_robot(name), friction=False, human=None, sensor_noise=False, **kw)
    assert p.h == pytest.approx(h)
    p.reset(dq0=np.array(dq0))
    E0, drift, ke_max = p.energy(), 0.0, 0.0
    zero = np.zeros(p.n)
    for k in range(10_000):
        p.step(zero)
        if k % 5 == 0:
            drift = max(drift, abs(p.energy() - E0))
            ke_max = max(ke_max, p.model.kinetic_energy(p.truth.q, p.truth.dq))
    assert p.t == pytest.approx(10.0)
    assert ke_max > 0.1                      # it really moved (and, for chain3, swung under gravity)
    assert drift / ke_max < 1e-6
    assert drift / abs(E0) < 1e-6


@pytest.mark.parametrize("integrator", ["imex", "rk4"])
@pytest.mark.parametrize("substeps", [1, 2])
@pytest.mark.parametrize("name", ["planar2", "chain7"])
def test_friction_only_dissipates_and_the_integrator_stays_stable(name, substeps, integrator, variant):
    spec = load_robot(name) if name == "planar2" else variant(name, lambda d: d.update(gravity=[0.0, 0.0, 0.0]))
    p = Plant(spec, substeps=substeps, human=None, sensor_noise=False, integrator=integrator)
    p.reset(dq0=np.full(spec.n, 0.8))
    E = [p.energy()]
    for _ in range(1500):
        p.step(np.zeros(spec.n))
        E.append(p.energy())
    E = np.array(E)
    ke0 = p.model.kinetic_energy(p.initial_q, np.full(spec.n, 0.8))
    assert np.all(np.diff(E) <= 1e-12 * ke0)            # never gains energy: no numerical chatter
    assert p.model.kinetic_energy(p.truth.q, p.truth.dq) < 1e-9 * ke0   # and comes to rest
    assert np.all(np.abs(p.truth.dq) < 1e-4)


def test_breakaway_friction_is_felt_at_the_output():
    """A torque below γ(f_s + f_c) barely moves the joint; above it the joint slides."""
    spec = load_robot("planar2")
    p = Plant(spec, human=None, sensor_noise=False)
    fr = spec.modules[0].friction
    breakaway = spec.modules[0].gear_ratio * (fr.static + fr.coulomb)
    for frac, moves in ((0.5, False), (1.3, True)):
        p.reset()
        for _ in range(300):
            p.step(np.array([frac * breakaway, 0.0]))
        assert (abs(p.truth.dq[0]) > 0.05) == moves, (frac, p.truth.dq)


def _plant_with_human(spec, **kw):
    z0 = Plant(spec, human=None).model.handle_position(spec.home_q)
    human = HumanLimb([20.0] * 3, [300.0] * 3, HandshakeIntention(z0, [0.0, 0.03, 0.0], 1.0, rng=2, ramp_s=0.2))
    return Plant(spec, human=human, **kw)


def test_truth_is_consistent_with_the_model_and_eq7():
    spec = load_robot("chain3")
    p = _plant_with_human(spec, sensor_noise=False)
    K, D = 60.0, 4.0
    for _ in range(800):
        tr = p.truth
        p.step(p.model.gravity(tr.q) - K * (tr.q - spec.home_q) - D * tr.dq)
    tr, m = p.truth, p.model
    assert np.allclose(tr.z, m.handle_position(tr.q)) and np.allclose(tr.dz, m.handle_velocity(tr.q, tr.dq))
    assert np.allclose(tr.f, 300.0 * (tr.z_hd - tr.z) - 20.0 * tr.dz)
    assert np.allclose(tr.z_hd, p.human.intention.position(tr.t))
    assert np.linalg.norm(tr.f) > 0.1
    ddq = m.forward_dynamics(tr.q, tr.dq, tr.u_motor, tr.f, tr.friction_motor)
    assert np.allclose(tr.ddq, ddq, rtol=1e-10, atol=1e-10)
    assert np.allclose(tr.tau_s, m.sensor_torque(tr.q, tr.dq, ddq, tr.u_motor, tr.friction_motor))
    assert np.allclose(tr.friction_motor, p.friction(tr.q, tr.dq))
    assert np.allclose(tr.effort, spec.gear_ratios * tr.u_motor)


def test_measurements_are_one_period_old_torques_and_quantised_positions(variant):
    spec = variant("planar2", lambda d: [m["sensors"].update(torque_noise_std=0.0) for m in d["modules"]])
    p = _plant_with_human(spec)
    truths = []
    for k in range(50):
        js, wr = p.measure(k * 1_000_000)
        truths.append(p.truth)
        assert js.stamp_ns == wr.stamp_ns == k * 1_000_000
        res = spec.modules[0].sensors.encoder_resolution
        assert np.all(np.abs(js.position - truths[-1].q) <= 0.5 * res + 1e-15)
        if k >= 1:
            assert np.array_equal(js.effort, truths[k - 1].tau_s)   # exactly one period old
        assert np.all(np.abs(wr.force - truths[-1].f) < 6 * 0.02)
        p.step(np.array([2.0 * np.sin(0.1 * k), -1.0]))
    again, _ = p.measure(50_000_000)
    twice, _ = p.measure(50_000_000)
    assert np.array_equal(again.effort, twice.effort) and np.array_equal(again.velocity, twice.velocity)


def test_sensor_noise_off_reads_the_current_truth():
    spec = load_robot("planar2")
    p = _plant_with_human(spec, sensor_noise=False)
    for k in range(5):
        p.step(np.array([1.0, -0.5]))
        js, wr = p.measure(k)
        assert np.array_equal(js.effort, p.truth.tau_s) and np.array_equal(wr.force, p.truth.f)


def test_commands_are_clamped_and_bad_ones_refused():
    spec = load_robot("planar2")
    p = Plant(spec, human=None, effort_limit_scale=0.5)
    p.step(np.array([1e3, -1e3]))
    assert np.allclose(p.truth.effort, [0.5 * 12.0, -0.5 * 12.0]) and p.saturated_cycles == 1
    with pytest.raises(ModelError, match="joint_2"):
        p.step(np.array([0.0, np.nan]))
    with pytest.raises(ModelError, match="shape"):
        p.step(np.zeros(3))
    with pytest.raises(ModelError, match="q0"):
        p.reset(q0=[0.0])
    with pytest.raises(ModelError):
        p.friction_estimate(0)


def _scenario(**extra):
    data = {"name": "t", "robot": "planar2.yaml", "duration_s": 3.0, "settle_s": 0.5, "seed": 4}
    for k, v in extra.items():
        node = data
        *path, last = k.split(".")
        for part in path:
            node = node.setdefault(part, {})
        node[last] = v
    return scenario_from_dict(data)


def test_make_plant_from_a_scenario():
    sc = _scenario(**{"plant.friction_estimate_error": 0.5, "plant.friction_scale": [1.0, 2.0],
                      "initial_q": [0.2, 1.3], "control.substeps": 3})
    p = make_plant(sc)
    assert p.substeps == 3 and p.period_s == pytest.approx(1e-3)
    assert np.allclose(p.truth.q, [0.2, 1.3])
    # the hand starts where the handle is
    assert np.allclose(p.human.intention.centre, p.model.handle_position(np.array([0.2, 1.3])))
    est = p.friction_estimate(1)
    assert (est.viscous, est.coulomb, est.static, est.stribeck) == pytest.approx((0.018, 0.045, 0.06, 20.0))
    assert p.friction_true(2).coulomb == pytest.approx(2.0 * 0.027)
    assert p.friction_true(1).coulomb == pytest.approx(0.033)


@pytest.mark.parametrize("key,value,named", [("plant.friction_scale", [1.0, 1.0, 1.0], "plant.friction_scale"),
                                             ("initial_q", [0.0, 0.1, 0.2], "initial_q")])
def test_make_plant_names_bad_scenario_keys(key, value, named):
    with pytest.raises(ScenarioError, match=named.replace(".", r"\.")):
        make_plant(_scenario(**{key: value}))


def test_seeded_runs_are_reproducible():
    def run(seed):
        p = make_plant(_scenario(), seed=seed)
        out = []
        for k in range(300):
            js, wr = p.measure(k)
            out.append(np.concatenate([js.position, js.velocity, js.effort, wr.force, p.truth.z_hd]))
            p.step(-20.0 * (js.position - p.spec.home_q) - 1.0 * js.velocity)
        return np.array(out)

    a, b, c = run(3), run(3), run(4)
    assert np.array_equal(a, b)
    assert not np.allclose(a, c)
    p = make_plant(_scenario(), seed=3)
    first = [p.measure(0)[0].effort.copy()] + [p.step(np.zeros(2)) or p.measure(k)[0].effort.copy() for k in range(1, 20)]
    p.reset()
    second = [p.measure(0)[0].effort.copy()] + [p.step(np.zeros(2)) or p.measure(k)[0].effort.copy() for k in range(1, 20)]
    assert np.array_equal(np.array(first), np.array(second))     # reset replays the same noise


def test_dbc_quantisation_of_command_and_measurements():
    p = Plant(load_robot("planar2"), human=None, dbc_quantisation=True)
    p.step(np.array([1.23456789, -0.0004]))
    assert p.truth.effort.tolist() == pytest.approx([1.235, -0.0])
    js, _ = p.measure(0)
    assert np.allclose(np.round(js.position / 1e-6) * 1e-6, js.position, atol=1e-12)
    assert np.allclose(np.round(js.effort / 1e-3) * 1e-3, js.effort, atol=1e-12)


def _shipped_scenarios():
    from mrm_common.scenario import config_dir

    return sorted(p.name for p in (config_dir() / "scenarios").glob("*.yaml"))


@pytest.mark.parametrize("name", _shipped_scenarios())
def test_every_shipped_scenario_builds_a_plant_that_runs(name):
    from mrm_common.scenario import load_scenario

    p = make_plant(load_scenario(name))
    q_ref = p.initial_q.copy()
    for k in range(100):
        js, wr = p.measure(k)
        p.step(p.model.gravity(js.position) - 40.0 * (js.position - q_ref) - 2.0 * js.velocity)
    assert np.all(np.isfinite(p.truth.q)) and np.all(np.abs(p.truth.q - q_ref) < 0.1)
    assert np.allclose(p.truth.z_hd, p.human.intention.position(p.t))
