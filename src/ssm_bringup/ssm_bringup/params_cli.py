"""``ssm-params``: the supervisor's complete parameter file from its layers (``param_layers``).

    ssm-params optimal                          # the complete file of an approach, on stdout
    ssm-params static -o static_full.yaml       # ... into a file
    ssm-params optimal --robot ur10             # ... on another robot (config/robots/ur10.yaml in between)
    ssm-params --layers my_common.yaml my_approach.yaml -o mine.yaml   # layers of one's own, later overriding
    ssm-params --all                            # regenerate config/<approach>.yaml, config/<robot>/<approach>.yaml
    ssm-params --check                          # exit 1 naming the complete files that differ from their layers

The result is what ``ros2 run ssm_supervisor supervisor --ros-args --params-file X.yaml`` takes. A missing
file, a key that is no supervisor parameter or a merged set that does not validate: one line naming the file
and the parameter, exit status 2.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from ssm_bringup.param_layers import (
    approach_layers,
    approach_text,
    complete_file,
    complete_files,
    complete_text,
    stale_complete_files,
)
from ssm_common.node_params import ParameterError


def source_config_dir() -> Path:
    """The config folder of the source tree (the packaged complete files are generated there)."""
    return Path(__file__).resolve().parent.parent / "config"


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="ssm-params", description=__doc__.split("\n\n")[0])
    p.add_argument("approach", nargs="?", help="an approach with a file in config/approaches (e.g. optimal)")
    p.add_argument("--robot", default=None, help="a robot with a layer in config/robots (default: the Panda)")
    p.add_argument("--layers", nargs="+", metavar="FILE", help="parameter files to merge, later overriding")
    p.add_argument("-o", "--output", help="write the complete file here (default: stdout)")
    p.add_argument("--all", action="store_true", help="regenerate config/<approach>.yaml for every approach")
    p.add_argument("--check", action="store_true", help="exit 1 if a complete file differs from its layers")
    p.add_argument("--config-dir", default=None, help="the config folder (default: the source tree's)")
    return p


def run(argv: Sequence[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    config = Path(args.config_dir) if args.config_dir else source_config_dir()
    if args.check:
        stale = stale_complete_files(config)
        for name, reason in stale.items():
            print(f"ssm-params: {config / name}: {reason} (run make params)", file=sys.stderr)
        return 1 if stale else 0
    if args.all:
        for approach, robot in complete_files(config):
            path = complete_file(config, approach, robot)
            path.parent.mkdir(exist_ok=True)
            path.write_text(approach_text(config, approach, robot), encoding="utf-8")
            print(f"ssm-params: wrote {path}")
        return 0
    if bool(args.approach) == bool(args.layers):
        raise ParameterError("give an approach or --layers FILE ... (ssm-params --help)")
    if args.layers:
        text = complete_text(args.layers, file_name=Path(args.output).name if args.output else "X.yaml")
    else:
        approach_layers(config, args.approach, args.robot)  # a clear error for an unknown approach or robot
        text = approach_text(config, args.approach, args.robot)
    if args.output:
        Path(args.output).write_text(text, encoding="utf-8")
    else:
        sys.stdout.write(text)
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    try:
        return run(argv)
    except (ParameterError, OSError) as exc:
        print(f"ssm-params: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
