"""The duration search's sampled trajectory against ``Trajectory.sample`` (eqs. (12), (17)).

``timing.evaluate._sample`` builds every phase's samples from coefficients kept per phase
duration (a coordinate search's candidates differ in one duration). The truth is the
trajectory module's own sampling at the same absolute times, which locates each time's phase
and evaluates the closed forms anew. Checked for random durations on shipped scenes, and for
a second duration vector that shares all but one duration with the first (the cache hit).
"""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from dcm_gym import planning, scenarios
from dcm_gym.contacts import com_wrench
from dcm_gym.timing import TimingSettings
from dcm_gym.timing.evaluate import _sample
from dcm_gym.timing.phases import make_problem

SCENES = {name: scenarios.load(name) for name in ("toro_hemisphere", "flat_walk")}


def _truth(problem, samples):
    starts = samples.trajectory.phase_start_times
    times = np.concatenate([starts[i] + t for i, t in enumerate(samples.local)])
    exact = samples.trajectory.sample(np.minimum(times, samples.trajectory.duration))
    return exact.com, com_wrench(exact.com, exact.vrp, problem.robot)


@settings(max_examples=25, deadline=None)
@given(
    name=st.sampled_from(sorted(SCENES)),
    seed=st.integers(0, 2**31 - 1),
    dt=st.sampled_from([0.01, 0.0025]),
)
def test_sampled_com_and_wrench_are_the_trajectorys(name, seed, dt):
    scene = SCENES[name]
    V = planning.initial_waypoints(scene)
    problem = make_problem(V, scene, TimingSettings())
    rng = np.random.default_rng(seed)
    durations = rng.uniform(0.1, 2.0, len(problem.phases))
    changed = durations.copy()
    changed[int(rng.integers(changed.size))] *= rng.uniform(0.5, 1.5)
    # the second vector reuses all but one phase's coefficients; the finer step reuses none
    for tau, step in ((durations, dt), (changed, dt), (durations, 0.5 * dt)):
        samples = _sample(problem, tau, step)
        com, wrench = _truth(problem, samples)
        np.testing.assert_allclose(samples.com, com, rtol=0.0, atol=1e-9)
        np.testing.assert_allclose(samples.wrench, wrench, rtol=1e-9, atol=1e-6)
        assert samples.offsets[-1] == com.shape[0]
        for T, t in zip(tau, samples.local, strict=True):  # every phase, at most step apart
            assert t[0] == 0.0 and abs(t[-1] - T) < 1e-12 and np.diff(t).max() <= step + 1e-12
