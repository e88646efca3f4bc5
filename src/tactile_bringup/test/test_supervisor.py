"""The supervisor starts processes together and stops them cleanly or by force."""

import signal
import sys
import time

import pytest
from tactile_bringup.supervisor import ProcessSpec, Supervisor

PY = sys.executable


def _spec(name: str, code: str) -> ProcessSpec:
    return ProcessSpec(name=name, argv=(PY, "-c", code))


def test_stop_interrupts_every_child():
    specs = [_spec(f"p{i}", "import time\nwhile True: time.sleep(0.05)") for i in range(3)]
    with Supervisor(specs, grace_s=5.0) as sup:
        time.sleep(0.3)
        assert all(code is None for code in sup.poll().values())
        codes = sup.stop()
    # Python exits on SIGINT with KeyboardInterrupt: a non-zero code, not a kill.
    assert set(codes) == {"p0", "p1", "p2"}
    assert all(code not in (0, -signal.SIGKILL) for code in codes.values())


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
