"""Training checkpoints that appear complete or not at all.

SB3's ``CheckpointCallback`` writes ``model_<steps>_steps.zip`` (and the VecNormalize
statistics and replay buffer beside it) straight under the final name, so a run killed while
it saves leaves a truncated zip that looks like a checkpoint. :class:`AtomicCheckpointCallback`
saves the same files, under the same names, through :func:`dcm_gym._atomic.atomic_path` (a
temporary file beside the final one, renamed when complete), as every other result file of the
project is written. :func:`save_model` and :func:`save_normalizer` do the same for one model
or VecNormalize file. :class:`SaveNormalizerOnBest` writes the VecNormalize statistics
beside EvalCallback's ``best_model.zip``, which SB3 saves without them.
"""

from __future__ import annotations

from pathlib import Path

from stable_baselines3.common.callbacks import BaseCallback, CheckpointCallback

from dcm_gym._atomic import atomic_path

__all__ = ["AtomicCheckpointCallback", "SaveNormalizerOnBest", "save_model", "save_normalizer"]


def save_model(model, path: str | Path) -> Path:
    """``model.save`` to ``path`` (a ``.zip``) through a temporary file; returns ``path``."""
    path = Path(path)
    with atomic_path(path) as temporary:
        model.save(temporary)
    return path


def save_normalizer(normalizer, path: str | Path) -> Path:
    """``VecNormalize.save`` to ``path`` through a temporary file; returns ``path``."""
    path = Path(path)
    with atomic_path(path) as temporary:
        normalizer.save(str(temporary))
    return path


class AtomicCheckpointCallback(CheckpointCallback):
    """SB3's ``CheckpointCallback`` (same options, names, files), each file written atomically."""

    def _on_step(self) -> bool:
        if self.n_calls % self.save_freq != 0:
            return True
        save_model(self.model, self._checkpoint_path(extension="zip"))
        buffer = getattr(self.model, "replay_buffer", None)
        if self.save_replay_buffer and buffer is not None:
            with atomic_path(self._checkpoint_path("replay_buffer_", extension="pkl")) as tmp:
                self.model.save_replay_buffer(tmp)
        normalizer = self.model.get_vec_normalize_env()
        if self.save_vecnormalize and normalizer is not None:
            save_normalizer(normalizer, self._checkpoint_path("vecnormalize_", extension="pkl"))
        return True


class SaveNormalizerOnBest(BaseCallback):
    """``callback_on_new_best`` of an EvalCallback: the training env's VecNormalize to ``path``.

    EvalCallback evaluates with the training env's statistics (it syncs them into the eval env
    first) and saves ``best_model.zip`` alone; this saves those statistics beside it, so that
    the best model can be loaded with the normalization it was evaluated with. Nothing is
    written when the training env has no VecNormalize.
    """

    def __init__(self, path: str | Path):
        super().__init__()
        self.path = Path(path)

    def _on_step(self) -> bool:
        normalizer = self.model.get_vec_normalize_env()
        if normalizer is not None:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            save_normalizer(normalizer, self.path)
        return True
