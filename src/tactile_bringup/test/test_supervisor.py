"""The supervisor starts processes together and stops them cleanly or by force."""

import signal
import sys
import time

import pytest
from tactile_bringup.supervisor import ProcessSpec, Supervisor

PY = sys.executable


def _spec(name: str, code: str) -> ProcessSpec:
    return ProcessSpec(name=name, argv=(PY, "-c", code))


def test_stop_interrupts_every_child(tmp_path):
    # Each child marks itself ready once inside its loop: a SIGINT sent while a child is
    # still starting Python (a slow host can take longer than any fixed sleep) would test
    # the interpreter's start-up, not the supervisor.
    # The default SIGINT handler is set explicitly: a child of a background job of a
    # non-interactive shell (how CI may start pytest) inherits SIGINT ignored, as the
    # project's nodes would too but for the handler rclpy installs.
    loop = ("import pathlib, signal, sys, time\n"
            "signal.signal(signal.SIGINT, signal.default_int_handler)\n"
            "pathlib.Path(sys.argv[1]).touch()\nwhile True: time.sleep(0.05)")
    marks = [tmp_path / f"p{i}.ready" for i in range(3)]
    specs = [ProcessSpec(name=f"p{i}", argv=(PY, "-c", loop, str(marks[i]))) for i in range(3)]
    with Supervisor(specs, grace_s=30.0) as sup:
        deadline = time.monotonic() + 60.0
        while not all(m.exists() for m in marks):
            assert time.monotonic() < deadline, "the children did not start within 60 s"
            time.sleep(0.05)
        assert all(code is None for code in sup.poll().values())
        codes = sup.stop()
    # Python exits on SIGINT with KeyboardInterrupt: a non-zero code, not a kill.
    assert set(codes) == {"p0", "p1", "p2"}
    assert all(code not in (0, -signal.SIGKILL) for code in codes.values()), codes


def test_child_ignoring_sigint_is_killed_after_grace():
    code = "import signal, time\nsignal.signal(signal.SIGINT, signal.SIG_IGN)\ntime.sleep(60)"
    sup = Supervisor([_spec("stubborn", code)], grace_s=0.5)
    sup.start()
    time.sleep(0.3)
    t0 = time.monotonic()
    codes = sup.stop()
    assert codes["stubborn"] == -signal.SIGKILL
    assert time.monotonic() - t0 < 5.0


def test_wait_any_reports_the_process_that_ended():
    specs = [_spec("short", "pass"), _spec("long", "import time; time.sleep(30)")]
    with Supervisor(specs, grace_s=2.0) as sup:
        assert sup.wait_any(timeout_s=10.0) == "short"
        assert sup.poll()["long"] is None


@pytest.mark.parametrize(
    ("specs", "grace"),
    [([], 1.0), ([ProcessSpec("a", ("true",)), ProcessSpec("a", ("true",))], 1.0),
     ([ProcessSpec("a", ("true",))], 0.0)],
)
def test_bad_graphs_are_refused(specs, grace):
    with pytest.raises(ValueError, match=r"at least one|unique|positive"):
        Supervisor(specs, grace_s=grace)
