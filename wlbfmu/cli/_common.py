"""Options and helpers shared by the subcommands."""

from __future__ import annotations

import argparse
import json
import math
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from solver.params import Bearing


def config_options() -> argparse.ArgumentParser:
    """Parent parser with ``--preset``, ``--config`` and ``--set``."""
    parent = argparse.ArgumentParser(add_help=False)
    group = parent.add_argument_group("bearing configuration")
    group.add_argument("--preset", metavar="NAME",
                       help="base preset: table1 (default, MODEL.md Table 1) or rig (Table 4)")
    group.add_argument("--config", metavar="FILE.toml",
                       help="TOML file with sections such as [geometry]; may set preset = \"rig\"")
    group.add_argument("--set", metavar="KEY=VALUE", dest="overrides", action="append", default=[],
                       help="override one key, e.g. --set geometry.clearance=1.2e-4 "
                            "(repeatable; `wlbfmu config` lists the keys)")
    return parent


def bearing_from(args: argparse.Namespace) -> Bearing:
    """The bearing selected by ``--preset``, ``--config`` and ``--set``."""
    from wlbfmu.config import load_config

    return load_config(args.preset, args.config, args.overrides)


def print_json(obj: Any) -> None:
    """Print one JSON object (strict JSON: no NaN)."""
    print(json.dumps(obj, indent=2, allow_nan=False))


def fmt(x: float | None, spec: str = ".4g") -> str:
    """Format a number for people (``n/a`` for a missing or non-finite value)."""
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "n/a"
    return format(x, spec)
