"""Start the whole tactile graph (simulator, feature node, learner) as separate processes.

The command-line twin of ``ros2 launch tactile_bringup tactile_graph.launch.py`` for machines
without the ros2 CLI, with the same arguments (``--params-file``, ``--objects-file``,
``--time-scale``, ``--model-dir``, ``--record``, ``--storage``). Ctrl-C or SIGTERM stops every
node cleanly. ``--time-scale`` runs the simulator faster than real time; the one rule of
``tactile_common.sim_time`` decides /clock and the recorder's ``use_sim_time`` (no other
node goes on sim time: the simulator is the clock, the feature node windows trials by
header stamps, the learner reads no clock).
"""

from __future__ import annotations

import argparse
import os
import shutil
import signal
import sys
from collections.abc import Sequence
from pathlib import Path
from types import FrameType

from tactile_common.sim_time import publishes_clock

from tactile_bringup.supervisor import ProcessSpec, Supervisor

NODES: tuple[tuple[str, str], ...] = (
    ("biotac_driver_sim", "biotac_sim_node"),
    ("texture_features", "texture_features_node"),
    ("transfer_learner", "transfer_learner_node"),
)


def executable(package: str, name: str) -> str:
    """Path of a node executable as `ros2 run` finds it (install/<pkg>/lib/<pkg>/<exe>)."""
    for prefix in filter(None, os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep)):
        candidate = Path(prefix) / "lib" / package / name
        if candidate.is_file():
            return str(candidate)
    found = shutil.which(name)
    if found is None:
        raise FileNotFoundError(
            f"executable {name!r} of package {package!r} not found; source scripts/env.sh "
            "after `make build`"
        )
    return found


def graph_specs(params_file: str | None, extra: Sequence[str],
                time_scale: float | None = None, *, objects_file: str | None = None,
                model_dir: str | None = None, record: str | None = None,
                storage: str = "sqlite3") -> list[ProcessSpec]:
    """The node processes, each given the same parameters file and --ros-args, then the
    launch file's arguments as parameters (an argument overrides the file); with
    ``record``, a bag recorder on sim time exactly when the simulator publishes /clock."""
    ros_args: list[str] = []
    if params_file:
        ros_args += ["--params-file", params_file]
    ros_args += list(extra)
    own: dict[str, list[tuple[str, object]]] = {
        "biotac_driver_sim": [("time_scale", time_scale), ("objects_file", objects_file)],
        "transfer_learner": [("model_dir", model_dir)],
    }
    nodes = list(NODES)
    if record:
        nodes.append(("tactile_bags", "bag_recorder"))
        own["tactile_bags"] = [
            ("path", record), ("storage", storage),
            ("use_sim_time", str(publishes_clock(time_scale or 1.0)).lower())]
    specs = []
    for package, exe in nodes:
        node_args = list(ros_args)
        for name, value in own.get(package, []):
            if value is not None:
                node_args += ["-p", f"{name}:={value}"]
        argv = [executable(package, exe)]
        if node_args:
            argv += ["--ros-args", *node_args]
        specs.append(ProcessSpec(name=exe, argv=tuple(argv)))
    return specs


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--params-file", help="ROS 2 parameters YAML given to every node")
    parser.add_argument("--objects-file", help="the simulator's object library YAML")
    parser.add_argument("--time-scale", type=float,
                        help="simulated seconds per wall second (the simulator's time_scale)")
    parser.add_argument("--model-dir", help="directory the learner persists its state in")
    parser.add_argument("--record", help="bag directory to record the graph's topics into "
                        "(must not exist)")
    parser.add_argument("--storage", choices=("sqlite3", "mcap"), default="sqlite3",
                        help="the bag's storage plugin")
    parser.add_argument(
        "ros_args", nargs=argparse.REMAINDER, help="further --ros-args for every node"
    )
    args = parser.parse_args(argv)
    if args.time_scale is not None and not 0.1 <= args.time_scale <= 100.0:
        parser.error("--time-scale must be in [0.1, 100]")
    extra = [a for a in args.ros_args if a != "--ros-args"]
    stopping = False

    def _stop(_signum: int, _frame: FrameType | None) -> None:
        nonlocal stopping
        stopping = True

    signal.signal(signal.SIGTERM, _stop)
    signal.signal(signal.SIGINT, _stop)
    specs = graph_specs(args.params_file, extra, args.time_scale,
                        objects_file=args.objects_file, model_dir=args.model_dir,
                        record=args.record, storage=args.storage)
    with Supervisor(specs) as graph:
        print(f"bringup: started {graph.pids()}; Ctrl-C stops the graph", flush=True)
        while not stopping:
            ended = graph.wait_any(timeout_s=0.2)
            if ended is not None:
                print(f"bringup: {ended} exited ({graph.poll()[ended]}); stopping", file=sys.stderr)
                break
        codes = graph.stop()
    print(f"bringup: stopped {codes}", flush=True)
    return 0 if stopping else 1


if __name__ == "__main__":
    raise SystemExit(main())
