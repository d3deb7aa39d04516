"""The SB3 callbacks' schedules, driven step by step."""

from types import SimpleNamespace

from cftrain.training.callbacks import Iteration, ProgressReport


def _drive(callback, steps, infos=lambda n: []):
    callback.model = SimpleNamespace(num_timesteps=0)
    callback.locals = {}
    for n in range(1, steps + 1):
        callback.model.num_timesteps = n
        callback.locals = {"infos": infos(n)}
        callback.on_step()


def test_refits_start_then_repeat_and_skip_the_last_step():
    seen = []
    _drive(Iteration(start=4, every=3, end=10, refit=lambda m, n: seen.append(n)), 10)
    assert seen == [4, 7]  # 10 is the last step: nothing would train with its refit


def test_progress_reports_the_mean_success_of_recent_episodes():
    reports = []
    done = {3: 0.5, 5: 1.0}
    infos = lambda n: [{"episode": {}, "fractional_success": done[n]}] if n in done else [{}]  # noqa: E731
    _drive(ProgressReport(lambda n, s: reports.append((n, s)), every=2), 6, infos)
    assert reports == [(2, None), (4, 0.5), (6, 0.75)]
