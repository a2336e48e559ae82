"""RunGuard: a slow emulation may finish, a stalled bridge is given up."""

from __future__ import annotations

from mrm_tools.run_guard import RunGuard


class Clock:
    def __init__(self) -> None:
        self.t = 100.0

    def __call__(self) -> float:
        return self.t


def test_a_run_slower_than_real_time_is_never_given_up_while_it_progresses():
    c = Clock()
    g = RunGuard(stall_s=5.0, now=c)
    for k in range(0, 100_000, 300):  # 300 cycles per second: 0.3× real time at 1 kHz, for 330 s
        c.t += 1.0
        assert g.check({"cycle": str(k)}) is None


def test_no_progress_for_stall_s_gives_up_and_says_where():
    c = Clock()
    g = RunGuard(stall_s=5.0, now=c)
    assert g.check({"cycle": "41"}) is None
    c.t += 4.9
    assert g.check({"cycle": "41"}) is None
    c.t += 0.2
    why = g.check({"cycle": "41"})
    assert why is not None and "no progress for 5 s" in why and "cycle 41" in why


def test_no_diagnostics_at_all_or_garbage_counts_as_no_progress():
    c = Clock()
    g = RunGuard(stall_s=2.0, now=c)
    assert g.check(None) is None
    c.t += 1.0
    assert g.check({"cycle": "not a number"}) is None
    c.t += 1.5
    why = g.check({})
    assert why is not None and "before its first cycle" in why


def test_watch_run_ends_with_the_bridge_a_dead_node_a_stall_or_an_interrupt():
    from mrm_tools.run_guard import watch_run

    said: list[str] = []
    t = [0.0]
    steps = []

    def step():
        steps.append(1)
        t[0] += 1.0

    # the bridge finishes after 3 steps: 0, and nothing said
    assert watch_run(step, lambda: len(steps) >= 3, lambda: {"cycle": str(len(steps))}, dict, lambda: False,
                     RunGuard(10.0, now=lambda: t[0]), "x", said.append) == 0 and len(steps) == 3 and said == []
    # another process died: 1, named
    steps.clear()
    assert watch_run(step, lambda: False, lambda: None, lambda: {"joint_2_controller": -9} if steps else {},
                     lambda: False, None, "x", said.append) == 1
    assert "joint_2_controller" in said[-1] and said[-1].startswith("[x] node(s) stopped unexpectedly")
    # the bridge stalls at one cycle: the guard gives up (0: the bridge's own code counts)
    steps.clear()
    assert watch_run(step, lambda: False, lambda: {"cycle": "7"}, dict, lambda: False,
                     RunGuard(5.0, now=lambda: t[0]), "x", said.append) == 0
    assert "no progress for 5 s (at cycle 7)" in said[-1] and 5 <= len(steps) <= 7
    # interrupted before anything: no step
    steps.clear()
    assert watch_run(step, lambda: False, lambda: None, dict, lambda: True, None, "x", said.append) == 0 and not steps
