"""The stable-baselines3 callbacks `agents.train.train` attaches to a run: the VecNormalize
statistics saved with each new best model, and a progress bar. SB3 and tqdm are imported only when
a callback is made (the ``[rl]`` extra)."""
from __future__ import annotations

__all__: list[str] = []


class _BestNormalizeSaver:
    """callback_on_new_best: writes the VecNormalize statistics of the new best model."""

    def __new__(cls, path):
        from stable_baselines3.common.callbacks import BaseCallback

        class Saver(BaseCallback):
            def _on_step(self) -> bool:
                from stable_baselines3.common.vec_env import VecNormalize

                from .files import save_vecnormalize
                env = self.model.get_env()
                if isinstance(env, VecNormalize):
                    save_vecnormalize(env, path)
                return True
        return Saver()


class _Progress:
    """tqdm progress bar over environment steps (SB3's own bar needs `rich`)."""

    def __new__(cls, total: int, desc: str):
        from stable_baselines3.common.callbacks import BaseCallback
        from tqdm.auto import tqdm

        class Bar(BaseCallback):
            def _on_training_start(self):
                self.bar = tqdm(total=total, desc=desc, unit="step")

            def _on_step(self) -> bool:
                self.bar.update(self.training_env.num_envs)
                return True

            def _on_training_end(self):
                self.bar.close()
        return Bar()
