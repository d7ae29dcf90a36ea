"""``wlbfmu config``: print the resolved bearing configuration."""

from __future__ import annotations

import argparse
from typing import Any

from ._common import bearing_from, print_json


def add_parser(sub: Any, parents: list[argparse.ArgumentParser]) -> None:
    """Register the subcommand."""
    p = sub.add_parser(
        "config", parents=parents, help="print the resolved configuration (keys, values, units)",
        description="Print every configuration key with its resolved value and unit. The output "
                    "is valid TOML: save it and pass it back with --config.",
    )
    p.add_argument("--json", action="store_true",
                   help='print {"config": {key: value}, "units": {key: unit}}')
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Resolve and print the configuration."""
    from wlbfmu.config import config_keys, config_to_dict, toml_value

    values = config_to_dict(bearing_from(args))
    units = {k.key: k.unit for k in config_keys()}
    if args.json:
        print_json({"config": values, "units": units})
        return 0
    width = max(map(len, values))
    print("# wlbfmu configuration: SI units, angles in degrees; reuse with --config FILE.toml")
    for key, value in values.items():
        unit = f"  # {units[key]}" if units[key] else ""
        print(f"{key:<{width}} = {toml_value(value):<14}{unit}".rstrip())
    return 0
