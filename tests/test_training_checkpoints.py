"""Training checkpoints are written atomically (dcm_gym.training.checkpoints).

The callback must write the same files under the same names as SB3's own
``CheckpointCallback`` (run side by side on the same training), each loadable; and a save that
dies half-way must leave no file under a checkpoint's name (SB3's callback leaves the
truncated one, which the second test shows too).
"""

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from stable_baselines3 import PPO  # noqa: E402
from stable_baselines3.common.callbacks import CheckpointCallback  # noqa: E402
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize  # noqa: E402

from dcm_gym.training.checkpoints import AtomicCheckpointCallback, save_model  # noqa: E402


def _model(seed=0):
    env = VecNormalize(DummyVecEnv([lambda: gym.make("CartPole-v1")]))
    return PPO("MlpPolicy", env, n_steps=16, batch_size=16, n_epochs=1, seed=seed, device="cpu")


def test_the_same_files_as_sb3s_callback_each_complete(tmp_path):
    ours, theirs = tmp_path / "ours", tmp_path / "theirs"
    for folder, cls in ((ours, AtomicCheckpointCallback), (theirs, CheckpointCallback)):
        callback = cls(
            save_freq=16, save_path=str(folder), name_prefix="model", save_vecnormalize=True
        )
        _model().learn(total_timesteps=48, callback=callback)
    names = sorted(p.name for p in ours.iterdir())
    assert names == sorted(p.name for p in theirs.iterdir())
    assert "model_32_steps.zip" in names and "model_vecnormalize_32_steps.pkl" in names
    for name in names:
        if name.endswith(".zip"):  # same seed, same training: the same weights
            a, b = PPO.load(ours / name, device="cpu"), PPO.load(theirs / name, device="cpu")
            for x, y in zip(a.policy.parameters(), b.policy.parameters(), strict=True):
                np.testing.assert_array_equal(x.detach().numpy(), y.detach().numpy())


def _dying_save(path, *args, **kwargs):
    with open(path, "wb") as handle:
        handle.write(b"PK\x03\x04 truncated")
    raise KeyboardInterrupt("killed while saving")


@pytest.mark.parametrize("cls", [AtomicCheckpointCallback, CheckpointCallback])
def test_a_save_that_dies_leaves_no_file_under_the_checkpoint_name(tmp_path, monkeypatch, cls):
    model = _model()
    monkeypatch.setattr(model, "save", _dying_save)
    callback = cls(save_freq=16, save_path=str(tmp_path), name_prefix="model")
    with pytest.raises(KeyboardInterrupt):
        model.learn(total_timesteps=32, callback=callback)
    left = sorted(p.name for p in tmp_path.iterdir())
    if cls is AtomicCheckpointCallback:
        assert left == []  # neither the checkpoint nor its temporary file
    else:  # SB3's own callback: the truncated file under the final name
        assert left == ["model_16_steps.zip"]


def test_save_model_replaces_a_checkpoint_only_when_complete(tmp_path):
    model = _model()
    path = save_model(model, tmp_path / "model.zip")
    before = path.read_bytes()
    monkeypatch = pytest.MonkeyPatch()
    monkeypatch.setattr(model, "save", _dying_save)
    try:
        with pytest.raises(KeyboardInterrupt):
            save_model(model, path)
    finally:
        monkeypatch.undo()
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["model.zip"]
