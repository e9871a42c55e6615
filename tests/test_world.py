import pytest

from app.sim.world import WorldConfig


def test_clock_advances_by_fixed_physics_steps(world):
    world.step()
    assert world.sim_time == pytest.approx(1 / 480)
    world.run_for(0.5)
    assert world.step_count == 1 + 30 * 8  # 0.5 s = 30 control periods of 8 steps


def test_step_hooks_run_before_every_physics_step(world):
    calls = []
    world.add_step_hook(lambda: calls.append(world.step_count))
    world.step_control_period()
    assert calls == list(range(8))  # each hook call sees the clock of the step it precedes


def test_control_period_must_be_whole_physics_steps():
    with pytest.raises(ValueError):
        WorldConfig(physics_dt=1 / 480, control_dt=1 / 100)


def test_falling_body_follows_gravity(world):
    import pybullet as p
    shape = p.createCollisionShape(p.GEOM_SPHERE, radius=0.05, physicsClientId=world.cid)
    body = p.createMultiBody(1.0, shape, -1, [0, 0, 10], physicsClientId=world.cid)
    p.changeDynamics(body, -1, linearDamping=0.0, physicsClientId=world.cid)
    world.run_for(0.5)
    z = p.getBasePositionAndOrientation(body, physicsClientId=world.cid)[0][2]
    n, dt = world.step_count, world.config.physics_dt
    # Semi-implicit Euler: velocity first, then position, every step.
    assert z == pytest.approx(10 - 9.81 * dt * dt * n * (n + 1) / 2, abs=1e-6)
