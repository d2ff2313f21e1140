"""The first compilation in a process is announced once, and only a real compilation (a cache miss) announces."""

from __future__ import annotations

from numba import njit

from rungait import compile_notice


def test_notice_once_on_first_compilation() -> None:
    said: list[str] = []
    compile_notice._state["said"] = False
    compile_notice.announce_first_compile(said.append)
    compile_notice.announce_first_compile(said.append)  # idempotent: one listener

    @njit(cache=False)
    def add_one(x: float) -> float:
        return x + 1.0

    assert said == []  # nothing compiled yet
    assert add_one(1.0) == 2.0  # compiles (float64)
    assert said == [compile_notice.COMPILE_NOTICE]
    assert add_one(2) == 3.0  # a second specialisation compiles again, but the notice is not repeated
    assert said == [compile_notice.COMPILE_NOTICE]
    assert "first run only" in said[0] and "about a minute on a 2-core machine" in said[0]


def test_no_notice_without_compilation() -> None:
    said: list[str] = []
    compile_notice._state["said"] = False
    compile_notice.announce_first_compile(said.append)

    @njit(cache=False)
    def twice(x: float) -> float:
        return 2.0 * x

    twice(1.0)
    said.clear()
    compile_notice._state["said"] = False
    assert twice(4.0) == 8.0  # already compiled for float64: no compile event
    assert said == []


def test_progress_bar_starts_with_the_first_evaluations(monkeypatch: object) -> None:
    """The bar (and so its rate and ETA) is created when the first batch is counted, not before compilation."""
    import tqdm as tqdm_module

    from rungait.commands._common import run_with_bar
    from rungait.optim import Progress
    from rungait.workflow import load_optimize_config

    created: list[dict[str, object]] = []

    class Recorder(tqdm_module.tqdm):  # type: ignore[misc]
        def __init__(self, *args: object, **kwargs: object) -> None:
            created.append(dict(kwargs))
            super().__init__(*args, **kwargs)

    monkeypatch.setattr(tqdm_module, "tqdm", Recorder)  # type: ignore[attr-defined]
    cfg = load_optimize_config(None, {"max_nfc": 120})

    def job(c: object, update: object) -> int:
        assert created == []  # "compiling": no bar yet
        for nfc in (40, 80, 120):
            update(Progress(nfc, 120, nfc // 40, 1.0, 3, None))  # type: ignore[operator]
        return 7

    assert run_with_bar(cfg, False, job) == 7  # type: ignore[arg-type]
    assert len(created) == 1
    assert created[0]["initial"] == 40 and created[0]["total"] == 120
