"""The run-size limits as pure functions (issue 36): where a run is refused, and the one line it gets.

`tests/test_refusals.py` holds the limits through the command line (a speed typed in m/s, the estimates
against the files written); these call `cosim.engine.limits` directly, on sizes worked out here: n steps
of h s simulate n h s; a table of r rows and c columns is r c values of 18 bytes each (the estimate
docs/usage.md states); a run exactly at a limit is allowed ("more than" is refused).
"""

import threading

import pytest

from cosim.engine import limits


def test_the_defaults_are_a_million_steps_and_a_gigabyte():
    # 1000 s at 1 ms, and 1 GB of results.csv (docs/usage.md).
    assert limits.current() == limits.DEFAULT
    assert limits.DEFAULT.max_steps == 1_000_000 and limits.DEFAULT.max_output_bytes == 1e9
    assert limits.DEFAULT.cause == ""


def test_steps_up_to_the_limit_run_and_one_more_is_refused_in_one_line():
    with limits.applied(limits.RunLimits(max_steps=2000)):
        limits.check_steps(2000, 1e-3)
        with pytest.raises(limits.RunSizeError) as e:
            limits.check_steps(2500.4, 2e-3, what="the walk")
    # 2500.4 steps of 2 ms: 5.0008 s simulated.
    assert str(e.value) == ("the walk would take 2,500 steps of 0.002 s (5.0008 s simulated), more than --max-steps "
                            "2,000; fix that, or raise --max-steps to run it anyway")
    assert "\n" not in str(e.value)


def test_a_lower_bound_of_the_steps_says_at_least():
    with limits.applied(limits.RunLimits(max_steps=2000)):
        with pytest.raises(limits.RunSizeError) as e:
            limits.check_steps(3000, 1e-3, what="the plan", at_least=True)
    assert str(e.value).startswith("the plan would take at least 3,000 steps of 0.001 s (3 s simulated), more than")


def test_the_likely_cause_is_named_when_known():
    with limits.applied(limits.RunLimits(max_steps=10, cause="--speed 0.03 mm/s: a speed in m/s?")):
        with pytest.raises(limits.RunSizeError, match=r"more than --max-steps 10; likely cause: --speed 0\.03 mm/s: "
                                                      r"a speed in m/s\?; fix that"):
            limits.check_steps(11, 1.0)
        with pytest.raises(limits.RunSizeError, match=r"more than --max-output 1e-06 MB; likely cause: --speed"):
            with limits.applied(limits.RunLimits(max_output_bytes=1.0, cause="--speed 0.03 mm/s")):
                limits.check_output(1, 1)
    # Without one, nothing between the limit and the fix.
    with limits.applied(limits.RunLimits(max_steps=10)):
        with pytest.raises(limits.RunSizeError) as e:
            limits.check_steps(11, 1.0)
    assert "likely cause" not in str(e.value) and "--max-steps 10; fix that" in str(e.value)


def test_the_output_estimate_is_eighteen_bytes_a_value():
    assert limits.output_bytes(1000, 10) == 180_000.0
    assert limits.output_bytes(0, 50) == 0.0
    assert limits.BYTES_PER_VALUE == 18


def test_a_table_up_to_the_limit_is_written_and_a_larger_one_refused():
    # 100,000 rows of 10 columns: 18 MB.
    with limits.applied(limits.RunLimits(max_output_bytes=18e6)):
        limits.check_output(100_000, 10)
        with pytest.raises(limits.RunSizeError) as e:
            limits.check_output(100_001, 10, name="ssp_results.csv")
    assert str(e.value) == ("the run would write about 18 MB to ssp_results.csv (100,001 rows of 10 columns), more "
                            "than --max-output 18 MB; fix that, or raise --max-output (MB) to write it anyway")


def test_a_run_that_writes_no_table_has_no_output_limit():
    with limits.applied(limits.RunLimits(max_output_bytes=None)):
        limits.check_output(10**12, 10**3)
    with limits.applied(limits.RunLimits(max_output_bytes=0.0)):
        limits.check_output(0, 10)
        with pytest.raises(limits.RunSizeError):
            limits.check_output(1, 1)


@pytest.mark.parametrize("n, text", [(999, "999 bytes"), (1000, "1 kB"), (1500, "1.5 kB"), (999_499, "999 kB"),
                                     (1_000_000, "1 MB"), (2.5e6, "2.5 MB"), (1e9, "1 GB"), (1.5e10, "15 GB")])
def test_sizes_read_in_the_largest_unit_they_reach(n, text):
    assert limits._size(n) == text


def test_limits_hold_for_their_block_and_their_thread_only():
    mine = limits.RunLimits(max_steps=5)
    seen = {}

    def other():
        seen["other"] = limits.current()

    with limits.applied(mine) as given:
        assert given is mine and limits.current() is mine
        t = threading.Thread(target=other)
        t.start()
        t.join()
    assert seen["other"] == limits.DEFAULT and limits.current() == limits.DEFAULT
    # Restored after an error in the block too.
    with pytest.raises(limits.RunSizeError):
        with limits.applied(mine):
            limits.check_steps(6, 1.0)
    assert limits.current() == limits.DEFAULT


def test_the_messages_name_the_run_and_the_table_by_default():
    with limits.applied(limits.RunLimits(max_steps=1, max_output_bytes=1.0)):
        with pytest.raises(limits.RunSizeError, match=r"^the run would take 2 steps of 1 s"):
            limits.check_steps(2, 1.0)
        with pytest.raises(limits.RunSizeError, match=r"^the run would write about 36 bytes to results\.csv \(1 rows"):
            limits.check_output(1, 2)
